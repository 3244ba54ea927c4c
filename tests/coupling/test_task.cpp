// Task-space laws (eq. 2 and 3): J^T F by hand, the gradient of the spring potential by finite
// differences through the test's closed-form kinematics, and the stance fade.
#include <gtest/gtest.h>

#include "helpers.hpp"

namespace exodyad::coupling::testing {
namespace {

const Vec5 kQA = vec5(0.08, 0.35, 0.15, -0.2, 0.6);  // A: left stance, right leg swinging
const Vec5 kQB = vec5(-0.03, 0.25, 0.05, -0.05, 0.3);
const Vec5 kQdA = vec5(0.1, -0.8, 0.4, 1.5, -0.9);
const Vec5 kQdB = vec5(-0.05, -0.5, 0.2, 1.1, -0.4);

CouplingSettings task(Direction d) {
  CouplingSettings s;
  s.space = Space::Task;
  s.direction = d;
  s.gains.task.K << 300, 150;
  s.gains.task.C << 20, 10;
  s.gains.task.r0 << 0.1, -0.02;
  return s;
}

// Bidirectional task coupling at its target gains at once, with a 0.1 s fade.
Coupling fading_coupling() {
  CouplingSettings s = immediate(task(Direction::Bidirectional));
  s.task_fade_time = 0.1;
  Coupling c(wide_limits());
  c.set_target(s);
  return c;
}

TEST(ClosedFormKinematics, JacobianMatchesFiniteDifferences) {
  for (Support st : {Support::LeftStance, Support::RightStance}) {
    const PointKinematics k = swing_kinematics(st, kQA, kQdA);
    for (int j = 0; j < 5; ++j) {
      Vec5 hi = kQA, lo = kQA;
      hi[j] += 1e-6;
      lo[j] -= 1e-6;
      const Vec2 fd = (swing_position(st, hi) - swing_position(st, lo)) / 2e-6;
      EXPECT_NEAR((k.J.col(j) - fd).norm(), 0.0, 1e-8) << j;
    }
  }
  // Standing straight: the swing ankle is level with the stance ankle.
  EXPECT_NEAR(swing_position(Support::LeftStance, Vec5::Zero()).norm(), 0.0, 1e-15);
}

// Synthetic kinematics with round numbers: F and J^T F by hand.
TEST(TaskCoupling, BidirectionalMatchesEquationsTwoAndThree) {
  CouplingInput a, b;
  for (CouplingInput* in : {&a, &b}) {
    in->gait.contact = model::Contact::LeftStance;
    in->swing_valid = true;
    in->swing_stance = Support::LeftStance;
  }
  a.swing.r << 0.40, 0.05;
  a.swing.rd << 0.9, 0.2;
  b.swing.r << 0.25, 0.01;
  b.swing.rd << 0.5, -0.1;
  a.swing.J << 0.1, 0.2, 0.3, 0.4, 0.5,  //
      -0.1, 0.0, 0.7, 0.0, 0.2;
  b.swing.J << 0.3, -0.2, 0.1, 0.6, 0.0,  //
      0.2, 0.1, 0.0, -0.4, 0.8;
  Coupling c(wide_limits());
  c.set_target(immediate(task(Direction::Bidirectional)));
  CouplingOutput out;
  c.step(a, b, kDt, out);
  // F_A = K (r_A - r_B - r0) + C (rd_A - rd_B)
  const double fx = 300 * (0.40 - 0.25 - 0.1) + 20 * (0.9 - 0.5);      // = 15 + 8 = 23
  const double fy = 150 * (0.05 - 0.01 + 0.02) + 10 * (0.2 - (-0.1));  // = 9 + 3 = 12
  const Vec5 ta =
      vec5(0.1 * fx - 0.1 * fy, 0.2 * fx, 0.3 * fx + 0.7 * fy, 0.4 * fx, 0.5 * fx + 0.2 * fy);
  const Vec5 tb =
      -vec5(0.3 * fx + 0.2 * fy, -0.2 * fx + 0.1 * fy, 0.1 * fx, 0.6 * fx - 0.4 * fy, 0.8 * fy);
  for (int i = 0; i < 5; ++i) {
    EXPECT_NEAR(out.tau_a[i], ta[i], 1e-12) << i;
    EXPECT_NEAR(out.tau_b[i], tb[i], 1e-12) << i;
  }
  EXPECT_EQ(out.task_fade, 1.0);
}

TEST(TaskCoupling, UnidirectionalBothWays) {
  for (Support st : {Support::LeftStance, Support::RightStance}) {
    const CouplingInput a = task_input(st, kQA, kQdA), b = task_input(st, kQB, kQdB);
    const Vec2 f = task(Direction::Bidirectional)
                       .gains.task.K.cwiseProduct(a.swing.r - b.swing.r - Vec2(0.1, -0.02)) +
                   Vec2(20, 10).cwiseProduct(a.swing.rd - b.swing.rd);
    for (Direction d : {Direction::BFollowsA, Direction::AFollowsB}) {
      Coupling c(wide_limits());
      c.set_target(immediate(task(d)));
      CouplingOutput out;
      c.step(a, b, kDt, out);
      if (d == Direction::BFollowsA) {
        EXPECT_EQ(out.tau_a, Vec5::Zero());
        // F_B = K (r_B - r_A + r0) + C (rd_B - rd_A) = -F_A, tau_B = J_B^T F_B
        EXPECT_NEAR((out.tau_b - b.swing.J.transpose() * (-f)).norm(), 0.0, 1e-12);
      } else {
        EXPECT_EQ(out.tau_b, Vec5::Zero());
        EXPECT_NEAR((out.tau_a - a.swing.J.transpose() * f).norm(), 0.0, 1e-12);
      }
    }
  }
}

// With C = 0, tau_int of each user is the gradient of V = 1/2 e^T K e, e = r_A - r_B - r0 (the
// user feels -grad V: a spring pulling the swing ankles together), in all 5 coordinates.
TEST(TaskCoupling, TorquesAreTheGradientOfTheSpringPotential) {
  CouplingSettings s = task(Direction::Bidirectional);
  s.gains.task.C.setZero();
  for (Support st : {Support::LeftStance, Support::RightStance}) {
    Coupling c(wide_limits());
    c.set_target(immediate(s));
    CouplingOutput out;
    c.step(task_input(st, kQA, kQdA), task_input(st, kQB, kQdB), kDt, out);
    const auto V = [&](const Vec5& qa, const Vec5& qb) {
      const Vec2 e = swing_position(st, qa) - swing_position(st, qb) - s.gains.task.r0;
      return 0.5 * (300 * e.x() * e.x() + 150 * e.y() * e.y());
    };
    const double h = 1e-6;
    for (int j = 0; j < 5; ++j) {
      Vec5 hi = kQA, lo = kQA;
      hi[j] += h;
      lo[j] -= h;
      EXPECT_NEAR(out.tau_a[j], (V(hi, kQB) - V(lo, kQB)) / (2 * h), 1e-6) << j;
      hi = kQB;
      lo = kQB;
      hi[j] += h;
      lo[j] -= h;
      EXPECT_NEAR(out.tau_b[j], (V(kQA, hi) - V(kQA, lo)) / (2 * h), 1e-6) << j;
    }
    EXPECT_GT(out.tau_a.cwiseAbs().maxCoeff(), 1.0);  // not a vacuous comparison
  }
}

TEST(TaskCoupling, ActsOnlyInTheSameSingleStance) {
  Coupling c(wide_limits());
  c.set_target(immediate(task(Direction::Bidirectional)));
  CouplingOutput out;
  CouplingInput a = task_input(Support::LeftStance, kQA, kQdA);
  CouplingInput b = task_input(Support::LeftStance, kQB, kQdB);
  b.gait.contact = model::Contact::DoubleStance;
  for (model::Contact contact :
       {model::Contact::DoubleStance, model::Contact::Flying, model::Contact::RightStance}) {
    b.gait.contact = contact;
    c.step(a, b, kDt, out);
    EXPECT_EQ(out.tau_a, Vec5::Zero());
    EXPECT_EQ(out.tau_b, Vec5::Zero());
  }
  EXPECT_FALSE(c.task_stance(a.gait, b.gait).has_value());
  b.gait.contact = model::Contact::LeftStance;
  EXPECT_EQ(c.task_stance(a.gait, b.gait), Support::LeftStance);
  c.step(a, b, kDt, out);
  EXPECT_GT(out.tau_a.norm(), 1.0);
}

// Fade in over the configured time while stretched: the factor moves by dt / T per tick, and
// every torque component changes by at most the per-tick bound (here the fade alone sets it).
TEST(TaskCoupling, FadeInAndOutIsGradual) {
  CouplingSettings s = immediate(task(Direction::Bidirectional));
  s.task_fade_time = 0.2;
  s.max_torque_rate = 1e12;  // the fade alone must be smooth
  Coupling c(wide_limits());
  c.set_target(s);
  const Vec5 zero = Vec5::Zero();
  // Static users, swing ankles 0.25 m apart horizontally: a stretched spring.
  const CouplingInput a = task_input(Support::LeftStance, vec5(0, 0.1, 0.1, 0.5, 0.2), zero);
  const CouplingInput b = task_input(Support::LeftStance, vec5(0, 0.2, 0.1, 0.1, 0.3), zero);
  CouplingInput a_off = a;
  a_off.gait.contact = model::Contact::DoubleStance;
  CouplingOutput out;
  // Reference: the full torque.
  Coupling full(wide_limits());
  full.set_target(immediate(task(Direction::Bidirectional)));
  full.step(a, b, kDt, out);
  const Vec5 full_a = out.tau_a;
  ASSERT_GT(full_a.cwiseAbs().maxCoeff(), 5.0);

  Vec5 prev = Vec5::Zero();
  const int ticks = static_cast<int>(std::ceil(0.2 / kDt));  // 67
  for (int n = 1; n <= ticks; ++n) {
    c.step(a, b, kDt, out);
    const double expect_fade = std::min(1.0, n * kDt / 0.2);
    EXPECT_NEAR(out.task_fade, expect_fade, 1e-9) << n;
    EXPECT_NEAR((out.tau_a - expect_fade * full_a).norm(), 0.0, 1e-9) << n;
    EXPECT_LE((out.tau_a - prev).cwiseAbs().maxCoeff(),
              full_a.cwiseAbs().maxCoeff() * kDt / 0.2 + 1e-9);
    prev = out.tau_a;
  }
  EXPECT_EQ(out.task_fade, 1.0);
  // A reaches double stance: fade out over the same time, toward exactly zero.
  for (int n = 1; n <= ticks; ++n) {
    c.step(a_off, b, kDt, out);
    EXPECT_LE((out.tau_a - prev).cwiseAbs().maxCoeff(),
              full_a.cwiseAbs().maxCoeff() * kDt / 0.2 + 1e-9);
    prev = out.tau_a;
  }
  EXPECT_EQ(out.task_fade, 0.0);
  EXPECT_EQ(out.tau_a, Vec5::Zero());
}

// The default per-tick bound holds through a fade-in with a strongly stretched spring.
TEST(TaskCoupling, FadeNeverExceedsThePerTickBound) {
  CouplingSettings s = task(Direction::Bidirectional);
  s.gains.task.K << 500, 500;
  s.task_fade_time = 0.01;  // a quick fade: the bound must take over
  Coupling c(wide_limits());
  c.set_target(s);
  CouplingOutput out;
  const Vec5 zero = Vec5::Zero();
  const CouplingInput a = task_input(Support::RightStance, vec5(0, 0.6, 0.2, 0, 0), zero);
  const CouplingInput b = task_input(Support::RightStance, vec5(0, -0.2, 0.4, 0, 0), zero);
  CouplingInput b_off = b;
  b_off.gait.contact = model::Contact::Flying;
  // Let the gains ramp in with B off the matching stance (no task force yet).
  for (int n = 0; n < 1000; ++n) c.step(a, b_off, kDt, out);
  ASSERT_EQ(out.tau_a, Vec5::Zero());
  const double bound = s.max_torque_rate * kDt;
  Vec5 prev[2] = {out.tau_a, out.tau_b};
  double largest = 0;
  for (int n = 0; n < 600; ++n) {
    c.step(a, (n / 150) % 2 ? b_off : b, kDt, out);  // stance matches, stops, matches again
    for (int u = 0; u < 2; ++u) {
      const Vec5& t = u ? out.tau_b : out.tau_a;
      const double change = (t - prev[u]).cwiseAbs().maxCoeff();
      EXPECT_LE(change, bound + 1e-9) << n;
      largest = std::max(largest, change);
      prev[u] = t;
    }
  }
  EXPECT_GT(largest, 0.99 * bound);  // the bound was what limited it
}

// A stance change while faded in (A steps onto the right foot before B): the left-stance force
// fades out completely before the right-stance one fades in; never mixed.
TEST(TaskCoupling, NewStanceWaitsForTheOldFadeOut) {
  Coupling c = fading_coupling();
  CouplingOutput out;
  const CouplingInput al = task_input(Support::LeftStance, kQA, kQdA);
  const CouplingInput bl = task_input(Support::LeftStance, kQB, kQdB);
  const CouplingInput ar = task_input(Support::RightStance, kQA, kQdA);
  const CouplingInput br = task_input(Support::RightStance, kQB, kQdB);
  for (int n = 0; n < 40; ++n) c.step(al, bl, kDt, out);
  ASSERT_EQ(out.task_fade, 1.0);
  c.step(ar, bl, kDt, out);  // mismatch for one tick
  EXPECT_EQ(c.task_stance(ar.gait, br.gait), Support::LeftStance);
  // Both in right stance now, but the engine still provides left-stance kinematics as asked.
  CouplingInput al_kin = ar, bl_kin = br;
  al_kin.swing = al.swing;
  al_kin.swing_stance = Support::LeftStance;
  bl_kin.swing = bl.swing;
  bl_kin.swing_stance = Support::LeftStance;
  double last = out.task_fade;
  while (out.task_fade > 0) {
    c.step(al_kin, bl_kin, kDt, out);
    EXPECT_LT(out.task_fade, last);
    EXPECT_EQ(out.task_stance, Support::LeftStance);
    last = out.task_fade;
  }
  EXPECT_EQ(c.task_stance(ar.gait, br.gait), Support::RightStance);
  c.step(ar, br, kDt, out);
  EXPECT_EQ(out.task_stance, Support::RightStance);
  EXPECT_GT(out.task_fade, 0.0);
}

// The kinematics go missing mid-fade (engine could not provide them): the last live torques
// fade out instead of dropping.
TEST(TaskCoupling, MissingKinematicsFadeOutTheLastTorques) {
  Coupling c = fading_coupling();
  CouplingOutput out;
  CouplingInput a = task_input(Support::LeftStance, kQA, kQdA);
  const CouplingInput b = task_input(Support::LeftStance, kQB, kQdB);
  for (int n = 0; n < 40; ++n) c.step(a, b, kDt, out);
  const Vec5 live = out.tau_a;
  a.swing_valid = false;
  c.step(a, b, kDt, out);
  EXPECT_NEAR((out.tau_a - out.task_fade * live).norm(), 0.0, 1e-12);
  EXPECT_GT(out.task_fade, 0.9);
}

}  // namespace
}  // namespace exodyad::coupling::testing
