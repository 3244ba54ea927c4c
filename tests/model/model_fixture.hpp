#pragma once
// Shared by the model tests: the URDF path, a loaded model and reproducible random states.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "model/model.hpp"
#include "planar_reference.hpp"

namespace exodyad::model::testing {

inline std::filesystem::path x2_urdf() {
  return std::filesystem::path(EXODYAD_SOURCE_DIR) / "hw" / "x2.urdf";
}

// States within and somewhat beyond the X2's range of motion (hip -40..120 deg,
// knee 0..120 deg), pitch +-30 deg, velocities up to 3 rad/s.
class RandomStates {
 public:
  explicit RandomStates(unsigned seed) : rng_(seed) {}
  Vec5 q() {
    std::uniform_real_distribution<double> pitch(-0.5, 0.5), hip(-0.8, 2.1), knee(-0.2, 2.1);
    return Vec5(pitch(rng_), hip(rng_), knee(rng_), hip(rng_), knee(rng_));
  }
  Vec5 qd() {
    std::uniform_real_distribution<double> v(-3, 3);
    return Vec5(v(rng_), v(rng_), v(rng_), v(rng_), v(rng_));
  }

 private:
  std::mt19937 rng_;
};

inline constexpr Support kAllSupports[] = {Support::LeftStance, Support::RightStance,
                                           Support::Hanging};

// The model's dynamics at (q, qd) agree with the reference: M within `tol`, C qd and g (larger
// numbers: velocities squared, gravity) within 10 tol.
inline ::testing::AssertionResult matches(const Dynamics& d, const reference::Mechanism& ref,
                                          const Vec5& q, const Vec5& qd, double tol) {
  const double dM = (d.M - ref.M(q)).cwiseAbs().maxCoeff();
  const double dC = (d.Cqd - ref.Cqd(q, qd)).cwiseAbs().maxCoeff();
  const double dg = (d.g - ref.g(q)).cwiseAbs().maxCoeff();
  if (dM < tol && dC < 10 * tol && dg < 10 * tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "at q = " << q.transpose() << ", qd = " << qd.transpose()
                                       << ": |dM| " << dM << ", |dCqd| " << dC << ", |dg| " << dg;
}

}  // namespace exodyad::model::testing
