// WECC's controller stage without a plant: closed-form cases, each limit and its bit, the
// infeasible and invalid cases, and the limits as a property over random states and commands.

#include <gtest/gtest.h>

#include <random>

#include "control/wecc.hpp"
#include "wecc_test_support.hpp"

namespace exodyad::control {
namespace {

constexpr double kDt = 0.003;

WeccConfig frictionless() {
  WeccConfig c;
  c.friction.coulomb.setZero();
  c.friction.viscous.setZero();
  c.rotor_inertia = Vec4::Constant(1.9);  // CORC's G
  return c;
}

JointLimits no_limits() {
  JointLimits l;
  l.torque_max.setConstant(kInf);
  l.torque_rate_max.setConstant(kInf);
  l.power_max.setConstant(kInf);
  l.velocity_max.setConstant(kInf);
  l.q_min.setConstant(-kInf);
  l.q_max.setConstant(kInf);
  return l;
}

ExoState resting_state(std::mt19937_64& rng) {
  ExoState s;
  s.dynamics.M = testing::random_inertia(rng);
  s.dynamics.Cqd = Vec5(0.3, -1.0, 0.5, 2.0, -0.2);
  s.dynamics.g = Vec5(10.0, -20.0, 5.0, 15.0, -3.0);
  s.q = Vec5(0.1, 0.4, 0.3, -0.2, 0.6);
  s.tau_int = Vec5(2.0, 3.0, -1.0, 0.5, -4.0);
  s.valid = true;
  return s;
}

// The paper's form (absolute VMC, error weighted in accelerations): with every limit off, pitch
// weight 0 and almost no regularization, the joint accelerations are met exactly. Independently
// of WECC's M^{-1} formulation: the pitch acceleration follows from the first (unactuated) row
// of (M + S'J_r S) qdd + h = S' u + tau_int, then u from the other four.
TEST(Wecc, UnconstrainedMeetsTheDesiredJointAccelerations) {
  std::mt19937_64 rng(1);
  WeccConfig c = frictionless();
  c.limits = no_limits();
  c.vmc_law = VmcLaw::kAbsolute;
  c.tracking_metric = TrackingMetric::kAcceleration;
  c.tracking_weight = Vec5(0.0, 1.0, 1.0, 1.0, 1.0);
  c.regularization = 1e-12;
  Wecc wecc(c);
  const ExoState s = resting_state(rng);
  const Vec5 desired(0.0, 1.0, -2.0, 0.0, 3.0);
  WeccOutput out;
  wecc.step(s, desired, kDt, out);
  ASSERT_EQ(out.status, QpStatus::kOptimal);
  EXPECT_TRUE(out.feasible);
  const Vec5 qdd_des = (s.tau_int - desired).cwiseQuotient(c.virtual_mass);
  model::Mat5 mb = s.dynamics.M;
  mb.diagonal().tail<4>() += c.rotor_inertia;
  const Vec5 h = s.dynamics.Cqd + s.dynamics.g;
  Vec5 qdd = qdd_des;
  qdd[0] = (s.tau_int[0] - h[0] - mb.row(0).tail<4>().dot(qdd_des.tail<4>())) / mb(0, 0);
  const Vec5 generalized = mb * qdd + h - s.tau_int;  // = S' u
  EXPECT_NEAR(generalized[0], 0.0, 1e-9);
  EXPECT_LT((out.motor_torque - generalized.tail<4>()).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((out.qdd_predicted - qdd).cwiseAbs().maxCoeff(), 1e-6);
  for (int j = 0; j < 4; ++j) EXPECT_EQ(out.active_limits[j], 0);
}

// The default form (incremental VMC, error weighted in generalized forces): unconstrained, the
// command is the model's inverse dynamics of the measured acceleration plus (1 + b) times the
// virtual-mass torque error, joint by joint: u_j = (Mb qdd + h - tau_int)_j + (1 + b)
// (tau_int - tau_int_des - Mv qdd)_j. A hand formula in torques, independent of the M^{-1} that
// WECC's desired acceleration goes through; the pitch's acceleration error is left to the wearer.
TEST(Wecc, UnconstrainedIncrementalLawIsInverseDynamicsPlusTheVirtualMassError) {
  std::mt19937_64 rng(11);
  WeccConfig c = frictionless();
  c.limits = no_limits();
  c.regularization = 1e-12;
  ASSERT_EQ(c.vmc_law, VmcLaw::kIncremental);
  ASSERT_EQ(c.tracking_metric, TrackingMetric::kTorque);
  for (int k = 0; k < 20; ++k) {
    Wecc wecc(c);
    ExoState s = resting_state(rng);
    std::normal_distribution<double> normal;
    for (int i = 0; i < 5; ++i) s.qdd[i] = 5.0 * normal(rng);
    const Vec5 desired(0.0, 1.0, -2.0, 0.5, 3.0);
    WeccOutput out;
    wecc.step(s, desired, kDt, out);
    ASSERT_EQ(out.status, QpStatus::kOptimal);
    model::Mat5 mb = s.dynamics.M;
    mb.diagonal().tail<4>() += c.rotor_inertia;
    const Vec5 inverse = mb * s.qdd + s.dynamics.Cqd + s.dynamics.g - s.tau_int;
    const double b = c.torque_feedback;
    for (int j = 0; j < 4; ++j) {
      const double error = s.tau_int[1 + j] - desired[1 + j] - c.virtual_mass[1 + j] * s.qdd[1 + j];
      EXPECT_NEAR(out.motor_torque[j], inverse[1 + j] + (1 + b) * error, 1e-6) << "joint " << j;
    }
    // With the measured acceleration and no torque error, it holds that acceleration.
    ExoState held = s;
    held.tau_int = desired + c.virtual_mass.cwiseProduct(s.qdd);
    Wecc fresh(c);
    fresh.step(held, desired, kDt, out);
    EXPECT_LT((out.qdd_desired - s.qdd).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(Wecc, FrictionFeedForwardIsAddedOnTopOfTheOptimum) {
  std::mt19937_64 rng(2);
  WeccConfig c = frictionless();
  c.limits = no_limits();
  Wecc plain(c);
  c.friction = FrictionConfig{};
  Wecc with_friction(c);
  ExoState s = resting_state(rng);
  // The left leg's joints move (the Coulomb sign follows the motion); the right leg's creep
  // below the 1 deg/s threshold against their intent (tau_int - desired = +0.5 and -4 Nm, both
  // past the deadband's ramp), so their sign must follow the intent, not the creep.
  s.qd.tail<4>() = Vec4(0.5, -0.5, -0.001, 0.001);
  WeccOutput a, b;
  plain.step(s, Vec5::Zero(), kDt, a);
  with_friction.step(s, Vec5::Zero(), kDt, b);
  const Vec4 sign(1.0, -1.0, 1.0, -1.0);
  const Vec4 ff =
      c.friction.coulomb.cwiseProduct(sign) + c.friction.viscous.cwiseProduct(s.qd.tail<4>());
  EXPECT_LT((b.friction_feedforward - ff).cwiseAbs().maxCoeff(), 1e-12)
      << "feed-forward " << b.friction_feedforward.transpose() << ", expected " << ff.transpose();
  // The regularization pulls toward the previous command (0) minus ff: a tiny shift only.
  EXPECT_LT((b.motor_torque - a.motor_torque - ff).cwiseAbs().maxCoeff(), 1e-2);
}

// A second solve in the same tick (the engine's, when a fault decouples the exo after its first
// solve) is bounded around the committed command, not around the unsent first answer; commit()
// moves the box.
TEST(Wecc, SolvingAgainDoesNotMoveTheRateBoxOnlyCommitDoes) {
  std::mt19937_64 rng(4);
  WeccConfig c = frictionless();
  c.limits = no_limits();
  c.limits.torque_rate_max.setConstant(1000.0);  // 3 Nm per tick
  const double step = 1000.0 * kDt;
  Wecc wecc(c);
  const ExoState s = resting_state(rng);
  const Vec4 sent(5.0, -5.0, 2.0, 0.0);
  wecc.commit(sent);
  WeccOutput first, second;
  wecc.solve(s, Vec5::Constant(40.0), kDt, first);    // far away: rate-bound upward
  wecc.solve(s, Vec5::Constant(-40.0), kDt, second);  // far the other way
  for (int j = 0; j < 4; ++j) {
    EXPECT_NEAR(std::abs(first.motor_torque[j] - sent[j]), step, 1e-9) << "joint " << j;
    EXPECT_NEAR(std::abs(second.motor_torque[j] - sent[j]), step, 1e-9) << "joint " << j;
    EXPECT_GT(std::abs(second.motor_torque[j] - first.motor_torque[j]), 1.5 * step);
  }
  EXPECT_EQ(wecc.committed(), sent);
  wecc.commit(second.motor_torque);
  WeccOutput third;
  wecc.solve(s, Vec5::Constant(-40.0), kDt, third);
  EXPECT_LE((third.motor_torque - second.motor_torque).cwiseAbs().maxCoeff(), step + 1e-9);
  EXPECT_GT((third.motor_torque - sent).cwiseAbs().maxCoeff(), 1.5 * step);
}

struct LimitCase {
  const char* name;
  int joint;
  std::uint8_t bit;
};

// Drives joint 0 (left hip) hard and returns the output.
WeccOutput push_left_hip(const WeccConfig& c, const ExoState& s, double tau_error) {
  Wecc wecc(c);
  Vec5 desired = s.tau_int;
  desired[1] -= tau_error;  // the user pushes tau_error more than desired: yield forward
  WeccOutput out;
  wecc.step(s, desired, kDt, out);
  return out;
}

TEST(Wecc, TorqueLimitBindsWithItsBit) {
  std::mt19937_64 rng(3);
  WeccConfig c = frictionless();
  c.limits = no_limits();
  c.limits.torque_max.setConstant(20.0);
  const WeccOutput out = push_left_hip(c, resting_state(rng), 200.0);
  EXPECT_NEAR(out.motor_torque[0], 20.0, 1e-9);
  EXPECT_EQ(out.active_limits[0], kLimitTorque);
  EXPECT_TRUE(out.feasible);
}

TEST(Wecc, RateLimitBindsWithItsBit) {
  std::mt19937_64 rng(4);
  WeccConfig c = frictionless();
  c.limits = no_limits();
  c.limits.torque_rate_max.setConstant(1000.0);  // 3 Nm per tick from 0
  const WeccOutput out = push_left_hip(c, resting_state(rng), 200.0);
  EXPECT_NEAR(out.motor_torque[0], 3.0, 1e-9);
  EXPECT_EQ(out.active_limits[0], kLimitRate);
}

TEST(Wecc, PowerLimitBindsWithItsBit) {
  std::mt19937_64 rng(5);
  WeccConfig c = frictionless();
  c.limits = no_limits();
  c.limits.power_max.setConstant(20.0);
  ExoState s = resting_state(rng);
  s.qd[1] = 2.0;  // 20 W at 2 rad/s: 10 Nm
  const WeccOutput out = push_left_hip(c, s, 200.0);
  EXPECT_NEAR(out.motor_torque[0], 10.0, 1e-9);
  EXPECT_EQ(out.active_limits[0], kLimitPower);
}

TEST(Wecc, VelocityLimitBindsWithItsBit) {
  std::mt19937_64 rng(6);
  WeccConfig c = frictionless();
  c.limits = no_limits();
  c.limits.velocity_max.setConstant(3.0);
  ExoState s = resting_state(rng);
  s.qd[1] = 2.99;
  const WeccOutput out = push_left_hip(c, s, 200.0);
  EXPECT_NEAR(s.qd[1] + out.qdd_predicted[1] * kDt, 3.0, 1e-9);
  EXPECT_EQ(out.active_limits[0], kLimitVelocity);
  EXPECT_TRUE(out.feasible);
}

TEST(Wecc, RangeLimitBindsWithItsBit) {
  std::mt19937_64 rng(7);
  WeccConfig c = frictionless();
  c.limits = no_limits();
  c.limits.q_max.setConstant(0.4 + 2e-5);
  ExoState s = resting_state(rng);  // left hip at 0.4, at rest
  const WeccOutput out = push_left_hip(c, s, 200.0);
  EXPECT_NEAR(s.q[1] + 0.5 * out.qdd_predicted[1] * kDt * kDt, 0.4 + 2e-5, 1e-12);
  EXPECT_EQ(out.active_limits[0], kLimitRange);
}

// Too fast toward the end of the range to stop within a tick: the torque box holds, the exo
// brakes as hard as it may, and the output says the limits conflicted.
TEST(Wecc, UnstoppableMotionBrakesWithFullTorqueAndIsFlagged) {
  std::mt19937_64 rng(8);
  WeccConfig c = frictionless();  // default limits: 70 Nm, 3 rad/s, hip up to 120 deg
  ExoState s = resting_state(rng);
  s.q[1] = c.limits.q_max[0] - 0.001;
  s.qd[1] = 2.5;
  c.limits.torque_rate_max.setConstant(kInf);
  c.limits.power_max.setConstant(kInf);  // else 95 W at 2.5 rad/s caps the torque at 38 Nm
  Wecc wecc(c);
  WeccOutput out;
  wecc.step(s, s.tau_int, kDt, out);
  EXPECT_FALSE(out.feasible);
  EXPECT_FALSE(out.fallback);
  EXPECT_NEAR(out.motor_torque[0], -70.0, 1e-9);
  EXPECT_EQ(out.active_limits[0], kLimitTorque | kLimitRange);
  EXPECT_GT(out.violation[0], 100.0);
  EXPECT_TRUE(out.motor_torque.allFinite());
}

// A straight knee read slightly hyperextended (below q_min = 0) at rest must not be thrown back
// into range: only further extension is prevented. (Asking for q_min within one tick would ask
// for 2 * 0.002 / dt^2 = 444 rad/s^2: a full-torque flexion.)
TEST(Wecc, SlightlyBeyondTheRangeAtRestCommandsNoJump) {
  std::mt19937_64 rng(9);
  WeccConfig c = frictionless();
  ExoState s = resting_state(rng);
  s.q[2] = -0.002;  // left knee
  // So that the reference meets qdd = 0 exactly: no rate limit, no trade-off with the pitch.
  c.limits.torque_rate_max.setConstant(kInf);
  c.tracking_weight[0] = 0.0;
  Wecc wecc(c);
  WeccOutput out;
  wecc.step(s, s.tau_int, kDt, out);
  EXPECT_TRUE(out.feasible);
  WeccConfig far = frictionless();
  far.limits.torque_rate_max.setConstant(kInf);
  far.tracking_weight[0] = 0.0;
  far.limits.q_min[1] = -1.0;  // the same state well inside the range
  Wecc reference(far);
  WeccOutput ref;
  reference.step(s, s.tau_int, kDt, ref);
  EXPECT_LT((out.motor_torque - ref.motor_torque).cwiseAbs().maxCoeff(), 0.01);
}

TEST(Wecc, InvalidInputHoldsThePreviousCommandWithinTheBox) {
  std::mt19937_64 rng(10);
  WeccConfig c = frictionless();
  Wecc wecc(c);
  ExoState s = resting_state(rng);
  WeccOutput out;
  wecc.step(s, Vec5::Zero(), kDt, out);
  const Vec4 first = out.motor_torque;
  s.tau_int[3] = std::nan("");
  wecc.step(s, Vec5::Zero(), kDt, out);
  EXPECT_TRUE(out.fallback);
  EXPECT_EQ(out.status, QpStatus::kInvalidProblem);
  EXPECT_TRUE(out.motor_torque.isApprox(first));
  s = resting_state(rng);
  s.dynamics.M(0, 0) = -1.0;  // not an inertia
  wecc.step(s, Vec5::Zero(), kDt, out);
  EXPECT_TRUE(out.fallback);
  EXPECT_TRUE(out.motor_torque.allFinite());
  wecc.step(s, Vec5::Zero(), std::nan(""), out);
  EXPECT_TRUE(out.fallback);
  EXPECT_TRUE(out.motor_torque.allFinite());
}

// Property: over random states, commands and limits, with the previous command chained as in the
// loop, the torque, power and rate limits always hold on the total command, the motion limits hold
// on the prediction whenever the tick is flagged feasible, and nothing is NaN.
TEST(Wecc, LimitsNeverExceededOverRandomStatesAndCommands) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  int infeasible = 0, bound = 0;
  for (int config_index = 0; config_index < 20; ++config_index) {
    const WeccConfig c = testing::random_config(rng);
    Wecc wecc(c);
    Vec4 previous = Vec4::Zero();
    for (int k = 0; k < 300; ++k) {
      const auto t = testing::random_tick(rng, c.limits, uni(rng) < 0.3);
      const double dt = 0.001 + 0.004 * uni(rng);
      WeccOutput out;
      wecc.step(t.state, t.tau_int_desired, dt, out);
      ASSERT_TRUE(out.motor_torque.allFinite());
      ASSERT_TRUE(out.qdd_predicted.allFinite());
      ASSERT_FALSE(out.fallback) << k;
      const Vec4 qd = t.state.qd.tail<4>();
      const Vec4 q = t.state.q.tail<4>();
      for (int j = 0; j < 4; ++j) {
        const double tau = out.motor_torque[j];
        const double tol = 1e-9 * (1.0 + std::abs(tau));
        ASSERT_LE(std::abs(tau), c.limits.torque_max[j] + tol);
        ASSERT_LE(std::abs(tau * qd[j]), c.limits.power_max[j] + tol * std::abs(qd[j]) + 1e-12);
        const bool pinned = (out.active_limits[j] & kLimitRate) &&
                            (out.active_limits[j] & (kLimitTorque | kLimitPower));
        if (!pinned) {
          ASSERT_LE(std::abs(tau - previous[j]), c.limits.torque_rate_max[j] * dt + tol);
        }
        if (out.active_limits[j] != 0) ++bound;
        if (!out.feasible) continue;
        const double qdd = out.qdd_predicted[1 + j];
        const double v_next = qd[j] + qdd * dt;
        ASSERT_LE(std::abs(v_next), c.limits.velocity_max[j] + 1e-7) << k;
        const double h = c.range_horizon > 0 ? c.range_horizon : dt;
        const double q_next = q[j] + qd[j] * h + 0.5 * qdd * h * h;
        ASSERT_LE(q_next, std::max(c.limits.q_max[j], q[j]) + 1e-9) << k;
        ASSERT_GE(q_next, std::min(c.limits.q_min[j], q[j]) - 1e-9) << k;
      }
      if (!out.feasible) ++infeasible;
      previous = out.motor_torque;
    }
  }
  // The campaign must visit saturated and conflicting cases.
  EXPECT_GT(infeasible, 200);
  EXPECT_GT(bound, 2000);
}

TEST(Wecc, IpoptSolverGivesTheSameCommands) {
  std::mt19937_64 rng(12);
  WeccConfig c;
  c.rotor_inertia = Vec4::Constant(1.9);
  Wecc exact(c);
  c.solver = SolverKind::kIpopt;
  Wecc ipopt(c);
  EXPECT_STREQ(exact.solver_name(), "active-set");
  EXPECT_STREQ(ipopt.solver_name(), "ipopt");
  for (int k = 0; k < 60; ++k) {
    const auto t = testing::random_tick(rng, c.limits, k % 5 == 0);
    WeccOutput a, b;
    exact.step(t.state, t.tau_int_desired, kDt, a);
    ipopt.step(t.state, t.tau_int_desired, kDt, b);
    ASSERT_EQ(a.feasible, b.feasible) << k;
    ASSERT_LT((a.motor_torque - b.motor_torque).cwiseAbs().maxCoeff(), 1e-6)
        << k << " feasible " << a.feasible << " " << to_string(a.status) << " " << a.iterations
        << " / " << to_string(b.status) << " " << b.iterations << "\n"
        << a.motor_torque.transpose() << "\n"
        << b.motor_torque.transpose();
  }
}

TEST(Wecc, RejectsBadConfigNamingTheField) {
  auto message = [](const WeccConfig& c) {
    try {
      Wecc w(c);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  WeccConfig c;
  c.virtual_mass[2] = 0.0;
  EXPECT_NE(message(c).find("WeccConfig.virtual_mass"), std::string::npos);
  c = WeccConfig{};
  c.regularization = 0.0;
  EXPECT_NE(message(c).find("regularization"), std::string::npos);
  c = WeccConfig{};
  c.limits.q_min[1] = 3.0;
  EXPECT_NE(message(c).find("JointLimits.q_min"), std::string::npos);
  c = WeccConfig{};
  c.limits.torque_max[0] = -1.0;
  EXPECT_NE(message(c).find("JointLimits.torque_max"), std::string::npos);
  c = WeccConfig{};
  c.friction.scale = 2.0;
  EXPECT_NE(message(c).find("FrictionConfig.scale"), std::string::npos);
}

}  // namespace
}  // namespace exodyad::control
