// Acceptance of the simulated dyad's physics: one user walking steadily for ten minutes
// in a transparent exo, and the paper's pair without coupling and with its soft and hard
// joint-space couplings (coupling layer, bidirectional), through the test-local transparency
// controller (transparency.hpp) and, as the engine will, through the control layer's estimator
// and WECC (wecc_walker.hpp). The numbers are printed for the report.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include "coupled_pair.hpp"
#include "coupling/coupling.hpp"
#include "gait_metrics.hpp"
#include "sim_fixture.hpp"
#include "wecc_walker.hpp"

namespace exodyad::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kDt = 0.003;

TEST(Walk, OneUserWalksSteadilyForTenMinutes) {
  testing::TransparentWalker w(testing::default_config(21), paper_user_a());
  testing::Recording first, last;
  constexpr int kSteps = static_cast<int>(600.0 / kDt);
  double pitch_max = 0;
  std::vector<double> strikes;
  for (int i = 0; i < kSteps; ++i) {
    w.step();
    const PlantTruth& t = w.exo.truth();
    ASSERT_TRUE(t.q.allFinite() && t.qd.allFinite()) << "at " << t.time << " s";
    pitch_max = std::max(pitch_max, std::abs(t.q[0]));
    if (t.heel_strike && t.heel_strike_leg == model::Leg::Left) strikes.push_back(t.time);
    if (t.time < 60) first.record(t);
    if (t.time >= 540) last.record(t);
  }
  EXPECT_LT(pitch_max, 10 * kDeg);
  // Cadence: the stride time of user A (2.4 s), within the felt torque's small slowing.
  ASSERT_GT(strikes.size(), 200u);
  double mean = 0, var = 0;
  for (std::size_t k = 1; k < strikes.size(); ++k) mean += strikes[k] - strikes[k - 1];
  mean /= static_cast<double>(strikes.size() - 1);
  for (std::size_t k = 1; k < strikes.size(); ++k)
    var += std::pow(strikes[k] - strikes[k - 1] - mean, 2);
  const double cv = std::sqrt(var / static_cast<double>(strikes.size() - 2)) / mean;
  EXPECT_NEAR(mean, 2.4, 0.1 * 2.4);
  EXPECT_LT(cv, 0.06);  // the profile's 2 % plus the interaction
  // Periodic: the mean cycle of the last minute is the first minute's.
  const auto a = testing::mean_cycle(first, 0, first.strikes[0], 2);
  const auto b = testing::mean_cycle(last, 0, last.strikes[0], 0);
  double rms = 0;
  for (int i = 0; i < testing::kCyclePoints; ++i) {
    rms += std::pow(a.hip[i] - b.hip[i], 2) + std::pow(a.knee[i] - b.knee[i], 2);
  }
  rms = std::sqrt(rms / (2 * testing::kCyclePoints));
  EXPECT_LT(rms, 2 * kDeg);
  model::JointPositions jp;
  w.exo.world_joint_positions(jp);
  std::printf(
      "10 min: %zu strides, stride %.3f s (cv %.3f), max |pitch| %.2f deg, first vs last "
      "minute mean cycle rms %.2f deg, hip %.1f m from the treadmill origin\n",
      strikes.size() - 1, mean, cv, pitch_max / kDeg, rms / kDeg, jp.hip.x());
}

struct Trial {
  testing::JointDifferences own, aligned;  // normalized to own heel strikes / to A's
  std::vector<double> phase;               // B's phase at A's left heel strikes
  std::size_t strides_a = 0, strides_b = 0;
};

// The paper's protocol: one minute on the treadmills, the first two gait cycles dropped; the
// treadmills started "around the same time" (B a third of a cycle out of step).
template <typename Walker>
Trial dyad_trial(double k, double c) {
  Walker a(testing::default_config(31), paper_user_a());
  Walker b(testing::default_config(32, 0.3), paper_user_b());
  coupling::Coupling coupling;
  coupling::CouplingSettings s;
  s.space = k > 0 ? coupling::Space::Joint : coupling::Space::None;
  s.direction = coupling::Direction::Bidirectional;
  s.gains.joint.K = Vec4::Constant(k);
  s.gains.joint.C = Vec4::Constant(c);
  coupling.set_target(s);
  testing::Recording ra, rb;
  testing::run_coupled_pair(a, b, coupling, 60.0, kDt, ra, rb);
  Trial t;
  t.own = testing::joint_differences(ra, rb, true, 2);
  t.aligned = testing::joint_differences(ra, rb, false, 2);
  t.phase = testing::phase_differences(ra, rb, 0);
  t.strides_a = ra.strikes[0].size();
  t.strides_b = rb.strikes[0].size();
  return t;
}

double late_phase_difference(const Trial& t) {
  return testing::mean_abs(t.phase, t.phase.size() - 10, t.phase.size());
}

void print(const char* name, const Trial& t) {
  std::printf(
      "%s: mean |diff| own heel strikes hip %.1f knee %.1f deg (peak %.1f %.1f); at A's "
      "heel strikes hip %.1f knee %.1f deg (peak %.1f %.1f); strides A %zu B %zu; "
      "|phase diff| first 5 %.3f, last 10 %.3f cycles\n",
      name, t.own.hip_mean / kDeg, t.own.knee_mean / kDeg, t.own.hip_peak / kDeg,
      t.own.knee_peak / kDeg, t.aligned.hip_mean / kDeg, t.aligned.knee_mean / kDeg,
      t.aligned.hip_peak / kDeg, t.aligned.knee_peak / kDeg, t.strides_a, t.strides_b,
      testing::mean_abs(t.phase, 0, 5), late_phase_difference(t));
}

// The paper's three stiffness conditions (same users, same seeds), printed.
struct Conditions {
  Trial nc, soft, hard;
};
template <typename Walker>
Conditions paper_conditions(const std::string& label) {
  Conditions c{dyad_trial<Walker>(0, 0), dyad_trial<Walker>(30, 4), dyad_trial<Walker>(70, 10)};
  print((label + "NC").c_str(), c.nc);
  print((label + "soft K=30 C=4").c_str(), c.soft);
  print((label + "hard K=70 C=10").c_str(), c.hard);
  return c;
}

TEST(Walk, PaperPairUncoupledSoftAndHard) {
  const auto [nc, soft, hard] = paper_conditions<testing::TransparentWalker>("");
  // Uncoupled, each normalized to his own heel strikes (the paper's NC figure): near the paper's
  // 10 deg (hip) and 11 deg (knee).
  EXPECT_NEAR(nc.own.hip_mean, 10 * kDeg, 4 * kDeg);
  EXPECT_NEAR(nc.own.knee_mean, 11 * kDeg, 5 * kDeg);
  // Uncoupled they drift apart (B's quicker steps); coupled they fall into step.
  EXPECT_GE(nc.strides_b, nc.strides_a + 3);
  EXPECT_GT(testing::mean_abs(nc.phase, 0, nc.phase.size()), 0.15);
  for (const Trial* t : {&soft, &hard}) {
    EXPECT_LE(t->strides_b, t->strides_a + 1);
    EXPECT_LT(late_phase_difference(*t), 0.1);
    EXPECT_LT(late_phase_difference(*t), testing::mean_abs(t->phase, 0, 3));
  }
  // The paper's order, coupled trials normalized to A's heel strikes as in the paper.
  EXPECT_GT(nc.own.hip_mean, soft.aligned.hip_mean);
  EXPECT_GT(soft.aligned.hip_mean, hard.aligned.hip_mean);
  EXPECT_GT(nc.own.knee_mean, soft.aligned.knee_mean);
  EXPECT_GT(soft.aligned.knee_mean, hard.aligned.knee_mean);
}

TEST(Walk, PaperPairThroughWecc) {
  // The same trials with the control layer's WECC (default configuration) rendering the
  // coupling. Reported; asserted only where WECC's present transparency allows: stable, the hard
  // coupling pulls the pair into step and together.
  const auto [nc, soft, hard] = paper_conditions<testing::WeccWalker>("WECC ");
  (void)soft;
  EXPECT_LT(late_phase_difference(hard), 0.1);
  EXPECT_GT(nc.own.hip_mean, hard.aligned.hip_mean);
  EXPECT_GT(nc.own.knee_mean, hard.aligned.knee_mean);
}

}  // namespace
}  // namespace exodyad::sim
