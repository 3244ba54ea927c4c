// Joint-space laws (the paper's eq. 1 and its unidirectional forms) against hand-computed values.
#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "helpers.hpp"

namespace exodyad::coupling::testing {
namespace {

// A state with a different value in every coordinate.
const Vec5 kQA = vec5(0.1, 0.7, 0.3, -0.2, 0.5);
const Vec5 kQB = vec5(-0.05, 0.2, 0.4, 0.1, 0.2);
const Vec5 kQdA = vec5(0.3, 1.0, -0.5, 0.3, 0.2);
const Vec5 kQdB = vec5(-0.2, 0.4, 0.5, -0.3, 0.1);

Gains example_gains() {
  Gains g;
  g.joint.K << 50, 20, 40, 10;
  g.joint.C << 2, 1, 3, 0.5;
  g.joint.q0 << kPi / 6, 0, 0, 0.1;
  return g;
}

CouplingOutput run_once(const CouplingSettings& s, const Vec5& qa, const Vec5& qb, const Vec5& qda,
                        const Vec5& qdb) {
  Coupling c(wide_limits());
  c.set_target(immediate(s));
  CouplingOutput out;
  c.step(joint_input(qa, qda), joint_input(qb, qdb), kDt, out);
  return out;
}

CouplingSettings joint(Direction d) {
  CouplingSettings s;
  s.space = Space::Joint;
  s.direction = d;
  s.gains = example_gains();
  return s;
}

// tau_A = K (q_A - q_B - q0) + C (qd_A - qd_B), per joint, worked out joint by joint.
Vec5 hand_tau_a() {
  return vec5(0,                                             // backpack: never coupled
              50 * (0.7 - 0.2 - kPi / 6) + 2 * (1.0 - 0.4),  // left hip
              20 * (0.3 - 0.4 - 0) + 1 * (-0.5 - 0.5),       // left knee
              40 * (-0.2 - 0.1 - 0) + 3 * (0.3 - (-0.3)),    // right hip
              10 * (0.5 - 0.2 - 0.1) + 0.5 * (0.2 - 0.1));   // right knee
}

TEST(JointCoupling, BidirectionalMatchesEquationOne) {
  const CouplingOutput out = run_once(joint(Direction::Bidirectional), kQA, kQB, kQdA, kQdB);
  const Vec5 expected = hand_tau_a();
  for (int i = 0; i < 5; ++i) {
    EXPECT_NEAR(out.tau_a[i], expected[i], 1e-12) << i;
    EXPECT_NEAR(out.tau_b[i], -expected[i], 1e-12) << i;
  }
  EXPECT_EQ(out.tau_a[0], 0.0);
  EXPECT_EQ(out.tau_b[0], 0.0);
}

TEST(JointCoupling, BFollowsALeaderFeelsNothing) {
  const CouplingOutput out = run_once(joint(Direction::BFollowsA), kQA, kQB, kQdA, kQdB);
  EXPECT_EQ(out.tau_a, Vec5::Zero());
  // tau_B = K (q_B - q_A + q0) + C (qd_B - qd_A)
  const Vec5 expected = vec5(
      0, 50 * (0.2 - 0.7 + kPi / 6) + 2 * (0.4 - 1.0), 20 * (0.4 - 0.3 + 0) + 1 * (0.5 - (-0.5)),
      40 * (0.1 - (-0.2) + 0) + 3 * (-0.3 - 0.3), 10 * (0.2 - 0.5 + 0.1) + 0.5 * (0.1 - 0.2));
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(out.tau_b[i], expected[i], 1e-12) << i;
}

TEST(JointCoupling, AFollowsBFollowerIsA) {
  const CouplingOutput out = run_once(joint(Direction::AFollowsB), kQA, kQB, kQdA, kQdB);
  EXPECT_EQ(out.tau_b, Vec5::Zero());
  const Vec5 expected = hand_tau_a();
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(out.tau_a[i], expected[i], 1e-12) << i;
}

TEST(JointCoupling, AsymmetricUsesEachUsersOwnGains) {
  CouplingSettings s = joint(Direction::Asymmetric);
  s.gains_b.joint.K << 10, 4, 8, 2;  // a softer spring on B
  s.gains_b.joint.C << 1, 0, 0, 0;
  s.gains_b.joint.q0 << 0.2, 0, 0, 0;
  const CouplingOutput out = run_once(s, kQA, kQB, kQdA, kQdB);
  const Vec5 expected_a = hand_tau_a();
  const Vec5 expected_b = vec5(0, 10 * (0.2 - 0.7 + 0.2) + 1 * (0.4 - 1.0), 4 * (0.4 - 0.3),
                               8 * (0.1 - (-0.2)), 2 * (0.2 - 0.5));
  for (int i = 0; i < 5; ++i) {
    EXPECT_NEAR(out.tau_a[i], expected_a[i], 1e-12) << i;
    EXPECT_NEAR(out.tau_b[i], expected_b[i], 1e-12) << i;
  }
}

TEST(JointCoupling, NoneIsTransparent) {
  CouplingSettings s = joint(Direction::Bidirectional);
  s.space = Space::None;
  const CouplingOutput out = run_once(s, kQA, kQB, kQdA, kQdB);
  EXPECT_EQ(out.tau_a, Vec5::Zero());
  EXPECT_EQ(out.tau_b, Vec5::Zero());
}

// A hip neutral angle of 30 deg: at rest with A's hip 30 deg more flexed than B's the spring is
// relaxed; with both hips equal, A is pushed toward flexion (A feels -tau_A > 0) and B toward
// extension.
TEST(JointCoupling, HipNeutralOffsetPushesAMoreFlexed) {
  CouplingSettings s;
  s.space = Space::Joint;
  s.gains.joint.K << 60, 0, 0, 0;
  s.gains.joint.q0 << kPi / 6, 0, 0, 0;
  const Vec5 zero = Vec5::Zero();
  const CouplingOutput relaxed =
      run_once(s, vec5(0, 0.1 + kPi / 6, 0, 0, 0), vec5(0, 0.1, 0, 0, 0), zero, zero);
  EXPECT_NEAR(relaxed.tau_a[1], 0.0, 1e-12);
  EXPECT_NEAR(relaxed.tau_b[1], 0.0, 1e-12);

  const CouplingOutput equal =
      run_once(s, vec5(0, 0.1, 0, 0, 0), vec5(0, 0.1, 0, 0, 0), zero, zero);
  EXPECT_NEAR(equal.tau_a[1], -60 * kPi / 6, 1e-12);  // A feels +31.4 Nm of flexion
  EXPECT_NEAR(equal.tau_b[1], 60 * kPi / 6, 1e-12);   // B feels 31.4 Nm of extension
}

// Conservation through the whole path (ramps, passivity controller, per-tick bound, saturation)
// with random states every tick and default (slow) ramps and bounds.
TEST(JointCoupling, BidirectionalConservesForRandomStates) {
  Coupling c;
  CouplingSettings s = joint(Direction::Bidirectional);
  c.set_target(s);
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> angle(-1.0, 1.5), speed(-4.0, 4.0);
  const auto random5 = [&](auto& dist) {
    return vec5(dist(rng), dist(rng), dist(rng), dist(rng), dist(rng));
  };
  CouplingOutput out;
  int nonzero = 0;
  for (int n = 0; n < 2000; ++n) {
    if (n == 1000) {  // and through a change of gains
      s.gains.joint.K << 90, 5, 0, 30;
      c.set_target(s);
    }
    c.step(joint_input(random5(angle), random5(speed)), joint_input(random5(angle), random5(speed)),
           kDt, out);
    for (int i = 0; i < 5; ++i) ASSERT_EQ(out.tau_a[i] + out.tau_b[i], 0.0) << n << " " << i;
    nonzero += out.tau_a.norm() > 1 ? 1 : 0;
  }
  EXPECT_GT(nonzero, 1500);  // the check was not vacuous
}

TEST(JointCoupling, UnidirectionalLeaderExactlyZeroForRandomStates) {
  for (Direction d : {Direction::BFollowsA, Direction::AFollowsB}) {
    Coupling c;
    c.set_target(joint(d));
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-2.0, 2.0);
    CouplingOutput out;
    for (int n = 0; n < 500; ++n) {
      const Vec5 qa = vec5(u(rng), u(rng), u(rng), u(rng), u(rng));
      const Vec5 qb = vec5(u(rng), u(rng), u(rng), u(rng), u(rng));
      c.step(joint_input(qa, qb), joint_input(qb, qa), kDt, out);
      const Vec5& leader = d == Direction::BFollowsA ? out.tau_a : out.tau_b;
      const Vec5& follower = d == Direction::BFollowsA ? out.tau_b : out.tau_a;
      ASSERT_EQ(leader, Vec5::Zero()) << n;
      if (n > 100) {
        ASSERT_GT(follower.norm(), 0.0) << n;
      }
    }
  }
}

TEST(JointCoupling, SaturatesPerJointAndReportsBits) {
  CouplingLimits lim;  // 39 Nm joints, 78 Nm backpack
  lim.torque_limit_b[3] = 10;
  Coupling c(lim);
  CouplingSettings s;
  s.space = Space::Joint;
  s.gains.joint.K << 100, 100, 10, 10;
  c.set_target(immediate(s));
  CouplingOutput out;
  // hip_L: 100 * 1 = 100 Nm -> 39; knee_L: 100 * -0.2 = -20 (free); hip_R: 10 * 1.5 = 15 on A
  // (free, 39) and -15 on B (limit 10); knee_R: 0.
  c.step(joint_input(vec5(0, 1, -0.2, 1.5, 0), Vec5::Zero()),
         joint_input(Vec5::Zero(), Vec5::Zero()), kDt, out);
  EXPECT_DOUBLE_EQ(out.tau_a[1], 39);
  EXPECT_DOUBLE_EQ(out.tau_a[2], -20);
  EXPECT_DOUBLE_EQ(out.tau_a[3], 15);
  EXPECT_DOUBLE_EQ(out.tau_b[1], -39);
  EXPECT_DOUBLE_EQ(out.tau_b[3], -10);
  EXPECT_EQ(out.channel[0].saturated, 1u << 1);
  EXPECT_EQ(out.channel[1].saturated, (1u << 1) | (1u << 3));
}

// The bidirectional joint coupling of kQA and kQB under a 100 Nm/s torque bound, settled (its
// torques well away from zero): what an input fault interrupts.
void settle(Coupling& c, CouplingOutput& out) {
  CouplingSettings s = joint(Direction::Bidirectional);
  s.max_torque_rate = 100;
  c.set_target(s);
  for (int n = 0; n < 2000; ++n) c.step(joint_input(kQA, kQdA), joint_input(kQB, kQdB), kDt, out);
}

TEST(JointCoupling, NonFiniteInputRampsTorquesDown) {
  Coupling c(wide_limits());
  CouplingOutput out;
  settle(c, out);
  const Vec5 before = out.tau_a;
  ASSERT_GT(before.cwiseAbs().maxCoeff(), 1.0);
  Vec5 bad = kQA;
  bad[2] = std::nan("");
  c.step(joint_input(bad, kQdA), joint_input(kQB, kQdB), kDt, out);
  EXPECT_TRUE(out.input_fault);
  EXPECT_TRUE(out.tau_a.allFinite());
  // One bounded step toward zero, not a jump.
  EXPECT_LE((out.tau_a - before).cwiseAbs().maxCoeff(), 100 * kDt + 1e-12);
  EXPECT_LT(out.tau_a.cwiseAbs().maxCoeff(), before.cwiseAbs().maxCoeff());
}

// A time step that is not positive (a clock that stood still or went back) or not a number gives
// no time to rate-limit by: an input fault, and the torques hold, in a release build too (a
// negative step moved them away from their target, past the rate bound).
TEST(JointCoupling, BadTimeStepHoldsTorques) {
  for (double dt : {0.0, -kDt, -1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    Coupling c(wide_limits());
    CouplingOutput out;
    settle(c, out);
    const Vec5 before_a = out.tau_a, before_b = out.tau_b;
    ASSERT_GT(before_a.cwiseAbs().maxCoeff(), 1.0);
    c.step(joint_input(kQA, kQdA), joint_input(kQB, kQdB), dt, out);
    EXPECT_TRUE(out.input_fault) << dt;
    EXPECT_EQ(out.tau_a, before_a) << dt;
    EXPECT_EQ(out.tau_b, before_b) << dt;
    // The next good step goes on from there, within the bound.
    c.step(joint_input(kQA, kQdA), joint_input(kQB, kQdB), kDt, out);
    EXPECT_FALSE(out.input_fault) << dt;
    EXPECT_LE((out.tau_a - before_a).cwiseAbs().maxCoeff(), 100 * kDt + 1e-12) << dt;
  }
}

}  // namespace
}  // namespace exodyad::coupling::testing
