// Dynamics of the three supports against an independent planar Lagrangian derivation
// (planar_reference.hpp), textbook double-pendulum formulas and physics (symmetry, positive
// definiteness, energy conservation).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <numbers>
#include <sstream>

#include "model/model.hpp"
#include "model_fixture.hpp"
#include "planar_reference.hpp"

namespace exodyad::model {
namespace {

using testing::kAllSupports;
using testing::RandomStates;
using testing::x2_urdf;

constexpr double kDeg = std::numbers::pi / 180;

class DynamicsTest : public ::testing::Test {
 protected:
  std::unique_ptr<const ExoModel> model = ExoModel::load(x2_urdf());
  ModelData data{*model};

  Dynamics dynamics(Support s, const Vec5& q, const Vec5& qd = Vec5::Zero()) {
    Dynamics d;
    compute_dynamics(*model, data, s, q, qd, d);
    return d;
  }
};

double max_abs(const Eigen::MatrixXd& m) { return m.cwiseAbs().maxCoeff(); }

TEST_F(DynamicsTest, MassMatrixIsSymmetricPositiveDefinite) {
  RandomStates states(20230424);
  for (const Support s : kAllSupports) {
    for (int i = 0; i < 200; ++i) {
      const Mat5 M = dynamics(s, states.q()).M;
      EXPECT_LT(max_abs(M - M.transpose()), 1e-12 * max_abs(M)) << to_string(s);
      const Eigen::SelfAdjointEigenSolver<Mat5> eig(M);
      EXPECT_GT(eig.eigenvalues().minCoeff(), 1e-4) << to_string(s);
    }
  }
}

TEST_F(DynamicsTest, AgreesWithIndependentPlanarLagrangian) {
  RandomStates states(7);
  for (const Support s : kAllSupports) {
    const auto ref = reference::make(s);
    // q = 0 (standing straight or hanging straight), a walking-like posture, and random states.
    std::vector<std::pair<Vec5, Vec5>> cases = {
        {Vec5::Zero(), Vec5(0.3, -0.2, 0.5, 1.0, -0.7)},
        {Vec5(0.1, 30 * kDeg, 5 * kDeg, -10 * kDeg, 60 * kDeg), Vec5(0.2, 1.5, -2, -1, 3)}};
    for (int i = 0; i < 4; ++i) cases.emplace_back(states.q(), states.qd());
    for (const auto& [q, qd] : cases) {
      EXPECT_TRUE(testing::matches(dynamics(s, q, qd), ref, q, qd, 1e-10)) << to_string(s);
    }
  }
}

// C(q, qd) qd from Christoffel symbols of KDL's own M (central differences):
// (C qd)_i = sum_jk (dM_ij/dq_k - 1/2 dM_jk/dq_i) qd_j qd_k.
TEST_F(DynamicsTest, CoriolisIsChristoffelOfMassMatrix) {
  RandomStates states(11);
  const double h = 1e-6;
  for (const Support s : kAllSupports) {
    for (int n = 0; n < 3; ++n) {
      const Vec5 q = states.q(), qd = states.qd();
      Mat5 dM[5];
      for (int k = 0; k < 5; ++k)
        dM[k] =
            (dynamics(s, q + h * Vec5::Unit(k)).M - dynamics(s, q - h * Vec5::Unit(k)).M) / (2 * h);
      Vec5 expected = Vec5::Zero();
      for (int i = 0; i < 5; ++i)
        for (int j = 0; j < 5; ++j)
          for (int k = 0; k < 5; ++k)
            expected[i] += (dM[k](i, j) - 0.5 * dM[i](j, k)) * qd[j] * qd[k];
      EXPECT_LT(max_abs(dynamics(s, q, qd).Cqd - expected), 1e-6) << to_string(s);
    }
  }
}

// g = dV/dq, with V from the model's potential_energy and from the reference.
TEST_F(DynamicsTest, GravityIsGradientOfPotential) {
  RandomStates states(13);
  const double h = 1e-6;
  for (const Support s : kAllSupports) {
    const auto ref = reference::make(s);
    for (int n = 0; n < 3; ++n) {
      const Vec5 q = states.q();
      EXPECT_NEAR(potential_energy(*model, data, s, q), ref.V(q), 1e-10) << to_string(s);
      Vec5 grad;
      for (int k = 0; k < 5; ++k)
        grad[k] = (potential_energy(*model, data, s, q + h * Vec5::Unit(k)) -
                   potential_energy(*model, data, s, q - h * Vec5::Unit(k))) /
                  (2 * h);
      EXPECT_LT(max_abs(dynamics(s, q).g - grad), 1e-6) << to_string(s);
    }
  }
}

// Backpack fixed (pitch 0), each leg a double pendulum hanging from the hip with thigh angle
// th1 = hip and shank angle th2 = hip - knee from the downward vertical. hw/x2.urdf: thigh 2.84 kg,
// COM 0.272 m, I 0.0419; shank+foot 2.36 kg, COM 0.352 m, I 0.0745; thigh length 0.39 m.
TEST_F(DynamicsTest, HangingLegsAreDoublePendulums) {
  const double m1 = 2.84, c1 = 0.272, I1 = 0.0419, m2 = 2.36, c2 = 0.352, I2 = 0.0745, l1 = 0.39;
  const double g0 = 9.81;
  const double configs[][2] = {{0, 0}, {30, 0}, {-20, 45}, {90, 60}, {120, 10}};
  for (const auto& c : configs) {
    const double hip = c[0] * kDeg, knee = c[1] * kDeg;
    const double th1 = hip, th2 = hip - knee;
    // V = -g [(m1 c1 + m2 l1) cos th1 + m2 c2 cos th2]; dV/dhip and dV/dknee:
    const double g_hip = g0 * ((m1 * c1 + m2 * l1) * std::sin(th1) + m2 * c2 * std::sin(th2));
    const double g_knee = -g0 * m2 * c2 * std::sin(th2);
    // Kinetic energy in (th1, th2): the classic double-pendulum inertia matrix, then mapped to
    // (hip, knee) with dth1 = dhip, dth2 = dhip - dknee.
    const double a = I1 + m1 * c1 * c1 + m2 * l1 * l1, b = m2 * l1 * c2 * std::cos(th1 - th2);
    const double d = I2 + m2 * c2 * c2;
    const double M_hh = a + 2 * b + d, M_hk = -(b + d), M_kk = d;
    for (const Leg leg : {Leg::Left, Leg::Right}) {
      const int ih = leg == Leg::Left ? kHipL : kHipR, ik = leg == Leg::Left ? kKneeL : kKneeR;
      Vec5 q = Vec5::Zero();
      q[ih] = hip;
      q[ik] = knee;
      const Dynamics dyn = dynamics(Support::Hanging, q);
      EXPECT_NEAR(dyn.g[ih], g_hip, 1e-9) << c[0] << " " << c[1];
      EXPECT_NEAR(dyn.g[ik], g_knee, 1e-9) << c[0] << " " << c[1];
      EXPECT_NEAR(dyn.M(ih, ih), M_hh, 1e-10);
      EXPECT_NEAR(dyn.M(ih, ik), M_hk, 1e-10);
      EXPECT_NEAR(dyn.M(ik, ik), M_kk, 1e-10);
      // The other leg is straight and hanging: no torque, no coupling to this leg.
      const int oh = leg == Leg::Left ? kHipR : kHipL, ok = leg == Leg::Left ? kKneeR : kKneeL;
      EXPECT_NEAR(dyn.g[oh], 0, 1e-12);
      EXPECT_NEAR(dyn.g[ok], 0, 1e-12);
      EXPECT_NEAR(dyn.M(ih, oh), 0, 1e-12);
      EXPECT_NEAR(dyn.M(ik, ok), 0, 1e-12);
    }
  }
}

// Upright (q = 0) the legs' COMs are on the vertical through the ankles and the backpack's COM
// is 0.25 m up and 0.10 m behind the hip: V = m_b g0 (0.25 cos p + 0.10 sin p) + const, so only
// the pitch sees a torque, dV/dpitch = m_b g0 0.10 (leaning forward lifts the COM); every joint
// torque vanishes at first order because the legs are vertical. Same for all three supports.
TEST_F(DynamicsTest, StandingStraightGravityByHand) {
  for (const Support s : kAllSupports) {
    const Dynamics d = dynamics(s, Vec5::Zero());
    EXPECT_NEAR(d.g[kPitch], 10.3 * 9.81 * 0.10, 1e-9) << to_string(s);
    for (int j = 1; j < 5; ++j) EXPECT_NEAR(d.g[j], 0, 1e-9) << to_string(s) << " " << j;
  }
}

TEST_F(DynamicsTest, StanceModelsAreMirrorImages) {
  RandomStates states(17);
  // Swapping the legs' coordinates turns the left stance model into the right one.
  Eigen::PermutationMatrix<5> swap;
  swap.indices() << kPitch, kHipR, kKneeR, kHipL, kKneeL;
  for (int n = 0; n < 10; ++n) {
    const Vec5 q = states.q(), qd = states.qd();
    const Dynamics l = dynamics(Support::LeftStance, q, qd);
    const Dynamics r = dynamics(Support::RightStance, swap * q, swap * qd);
    EXPECT_LT(max_abs(Mat5(swap * l.M * swap.transpose()) - r.M), 1e-10);
    EXPECT_LT(max_abs(Vec5(swap * l.Cqd) - r.Cqd), 1e-9);
    EXPECT_LT(max_abs(Vec5(swap * l.g) - r.g), 1e-9);
  }
}

TEST_F(DynamicsTest, BlendIsConvexCombinationAndClamps) {
  const Vec5 q(0.05, 0.4, 0.3, -0.1, 0.6), qd(0.1, 1, -1, 0.5, 2);
  const Dynamics l = dynamics(Support::LeftStance, q, qd);
  const Dynamics r = dynamics(Support::RightStance, q, qd);
  Dynamics b;
  compute_blended_dynamics(*model, data, 0.3, q, qd, b);
  EXPECT_LT(max_abs(b.M - (0.3 * l.M + 0.7 * r.M)), 1e-12);
  EXPECT_LT(max_abs(b.Cqd - (0.3 * l.Cqd + 0.7 * r.Cqd)), 1e-12);
  EXPECT_LT(max_abs(b.g - (0.3 * l.g + 0.7 * r.g)), 1e-12);
  compute_blended_dynamics(*model, data, 1.5, q, qd, b);
  EXPECT_EQ(b.M, l.M);
  EXPECT_EQ(b.g, l.g);
  compute_blended_dynamics(*model, data, -0.5, q, qd, b);
  EXPECT_EQ(b.M, r.M);
  compute_blended_dynamics(*model, data, std::nan(""), q, qd, b);
  EXPECT_EQ(b.g, r.g);
  EXPECT_GT(max_abs(l.g - r.g), 1.0);  // the blend is not trivially between equal models
}

// Free motion (no joint torques) integrated with classical RK4 at 0.5 ms for 10 s. Drift is
// measured against the largest kinetic energy reached (the energy that was exchanged).
TEST_F(DynamicsTest, FreeMotionConservesEnergy) {
  const double dt = 5e-4;
  for (const Support s : kAllSupports) {
    const auto ref = reference::make(s);
    const auto accel = [&](const Vec5& q, const Vec5& qd) {
      const Dynamics d = dynamics(s, q, qd);
      return Vec5(d.M.ldlt().solve(-d.Cqd - d.g));
    };
    const auto energy = [&](const Vec5& q, const Vec5& qd, double* kinetic) {
      *kinetic = 0.5 * qd.dot(dynamics(s, q).M * qd);
      return *kinetic + ref.V(q);
    };
    Vec5 q(0.1, 0.3, 0.2, -0.2, 0.4), qd(0.5, -0.3, 0.2, 0.4, -0.1);
    double kinetic = 0, max_kinetic = 0, max_drift = 0;
    const double e0 = energy(q, qd, &kinetic);
    for (int step = 0; step < static_cast<int>(10.0 / dt); ++step) {
      const Vec5 k1q = qd, k1v = accel(q, qd);
      const Vec5 k2q = qd + 0.5 * dt * k1v, k2v = accel(q + 0.5 * dt * k1q, k2q);
      const Vec5 k3q = qd + 0.5 * dt * k2v, k3v = accel(q + 0.5 * dt * k2q, k3q);
      const Vec5 k4q = qd + dt * k3v, k4v = accel(q + dt * k3q, k4q);
      q += dt / 6 * (k1q + 2 * k2q + 2 * k3q + k4q);
      qd += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
      if (step % 20 == 0) {
        max_drift = std::max(max_drift, std::abs(energy(q, qd, &kinetic) - e0));
        max_kinetic = std::max(max_kinetic, kinetic);
      }
    }
    ASSERT_GT(max_kinetic, 10.0) << to_string(s);  // it really moved
    EXPECT_LT(max_drift / max_kinetic, 1e-3) << to_string(s) << " drift " << max_drift;
    std::ostringstream drift;
    drift << std::scientific << max_drift / max_kinetic << " of " << max_kinetic << " J";
    const char* name = s == Support::LeftStance    ? "relative_drift_left_stance"
                       : s == Support::RightStance ? "relative_drift_right_stance"
                                                   : "relative_drift_hanging";
    RecordProperty(name, drift.str());
  }
}

}  // namespace
}  // namespace exodyad::model
