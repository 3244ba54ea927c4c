// The simulated exo's physics: the models add up, the interaction torque is the exo side of the
// split of exo and user, energy is conserved without friction and muscles, saturation, heel
// strikes and their impact, determinism, fault hooks, standing, the visual-reference hook.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "model/model.hpp"
#include "sim/impact.hpp"
#include "sim_fixture.hpp"

namespace exodyad::sim {
namespace {

using model::Leg;
using model::Support;
using testing::default_config;
constexpr double kDeg = std::numbers::pi / 180.0;

TEST(SimulatedExo, PlantIsTheExoPlusTheUser) {
  const auto urdf_model = model::ExoModel::load(testing::x2_urdf());
  SimulatedExo exo(default_config(), paper_user_a());
  EXPECT_NEAR(exo.exo_model().total_mass(), urdf_model->total_mass(), 1e-12);
  EXPECT_NEAR(exo.body_model().total_mass(), 75.0, 1e-9);
  EXPECT_NEAR(exo.total_mass(), urdf_model->total_mass() + 75.0, 1e-9);
  SimulatedExoConfig heavy = default_config();
  heavy.exo_mass_scale = 1.2;
  SimulatedExo h(heavy, paper_user_a());
  EXPECT_NEAR(h.exo_model().total_mass(), 1.2 * urdf_model->total_mass(), 1e-9);
  EXPECT_NEAR(h.total_mass(), 1.2 * urdf_model->total_mass() + 75.0, 1e-9);
}

TEST(SimulatedExo, InteractionTorqueIsWhatTheUserAppliesBeyondHisOwnBody) {
  // Exo side (how the plant defines tau_int): M_exo qdd + C_exo qd + g_exo - S' tau_strain.
  // User side, from an independent model of the body alone: the user's generalized force minus
  // what his own body takes, tau_human - (M_body qdd + C_body qd + g_body). They agree only if
  // the plant's dynamics are exactly exo + body (the payloads placed as the body model's
  // segments), at the state where the period's dynamics were evaluated.
  testing::TransparentWalker w(default_config(5), paper_user_a());
  model::ModelData body_data(w.exo.body_model());
  model::Dynamics body;
  int checked = 0, stopped = 0;
  for (int i = 0; i < 1500; ++i) {
    const PlantTruth before = w.exo.truth();
    w.step();
    const PlantTruth& t = w.exo.truth();
    model::compute_blended_dynamics(w.exo.body_model(), body_data, before.stance_factor, before.q,
                                    before.qd, body);
    // An end stop acts between the exo's links: the exo side sees it as interaction.
    Vec5 user_side = t.tau_human - (body.M * t.qdd + body.Cqd + body.g);
    user_side.tail<4>() += t.tau_stop;
    stopped += t.tau_stop.squaredNorm() > 0;
    ASSERT_LT((user_side - t.tau_int).cwiseAbs().maxCoeff(), 1e-6 * (1 + t.tau_int.norm()))
        << "step " << i << ": user side " << user_side.transpose() << ", exo side "
        << t.tau_int.transpose();
    ++checked;
  }
  EXPECT_EQ(checked, 1500);
  EXPECT_GT(stopped, 0);  // the knee reached its stop at full extension now and then
}

TEST(SimulatedExo, StrainGaugeSeesTheDriveMinusRotorAndFriction) {
  testing::TransparentWalker w(default_config(2), paper_user_a());
  for (int i = 0; i < 300; ++i) {
    w.step();
    const PlantTruth& t = w.exo.truth();
    const Vec4 expected =
        t.tau_motor - w.exo.config().rotor_inertia.cwiseProduct(t.qdd.tail<4>()) - t.tau_friction;
    ASSERT_LT((t.tau_strain - expected).cwiseAbs().maxCoeff(), 1e-9);
    // Friction: Coulomb (smoothed) plus viscous at the joint velocity, CORC's values; the
    // implicit step evaluates it at the end of the substep, within a few Nm s/rad * h * qdd.
    const FrictionModel& f = w.exo.config().friction;
    for (int j = 0; j < 4; ++j) {
      const double v = t.qd[j + 1];
      const double nominal = f.viscous[j] * v + f.coulomb[j] * std::tanh(v / f.smoothing_velocity);
      if (std::abs(v) > 0.05) {
        EXPECT_NEAR(t.tau_friction[j], nominal, 0.5) << j;
      }
    }
  }
}

double mechanical_energy(SimulatedExo& exo, model::ModelData& data, double alpha) {
  // The blended plant is the Lagrangian alpha L_left + (1 - alpha) L_right: its energy is the
  // same blend of the two stances' energies (plus the rotors').
  const PlantTruth& t = exo.truth();
  model::Dynamics d;
  model::compute_blended_dynamics(exo.plant_model(), data, alpha, t.q, t.qd, d);
  model::Mat5 mb = d.M;
  mb.diagonal().tail<4>() += exo.config().rotor_inertia;
  const double v =
      alpha * model::potential_energy(exo.plant_model(), data, Support::LeftStance, t.q) +
      (1 - alpha) * model::potential_energy(exo.plant_model(), data, Support::RightStance, t.q);
  return 0.5 * t.qd.dot(mb * t.qd) + v;
}

TEST(SimulatedExo, WithoutFrictionAndMusclesEnergyIsConserved) {
  // A limp user standing in a passive, frictionless exo sags; gravity turns potential into
  // kinetic energy and the sum stays (up to the first-order integrator's error).
  SimulatedExoConfig c = default_config();
  c.walking = false;  // standing: the phase does not advance, the stance factor stays 0.5
  c.user_active = false;
  c.friction.viscous.setZero();
  c.friction.coulomb.setZero();
  c.substeps = 1;
  c.control_period = 0.0005;
  SimulatedExo exo(c, paper_user_a());
  model::ModelData data(exo.plant_model());
  const double e0 = mechanical_energy(exo, data, 0.5);
  double max_kinetic = 0, max_drift = 0;
  for (int i = 0; i < 600; ++i) {  // 0.3 s
    exo.step(Vec4::Zero());
    const PlantTruth& t = exo.truth();
    ASSERT_TRUE(((t.q.tail<4>() - c.stop_min).array() >= 0).all()) << "hit a stop at " << i;
    model::Dynamics d;
    model::compute_blended_dynamics(exo.plant_model(), data, 0.5, t.q, t.qd, d);
    max_kinetic = std::max(max_kinetic, 0.5 * t.qd.dot(d.M * t.qd));
    max_drift = std::max(max_drift, std::abs(mechanical_energy(exo, data, 0.5) - e0));
  }
  EXPECT_GT(max_kinetic, 1.0);  // it did sag
  EXPECT_LT(max_drift, 0.02 * max_kinetic) << "kinetic " << max_kinetic;
}

TEST(SimulatedExo, DrivesSaturate) {
  SimulatedExo exo(default_config(), paper_user_a());
  exo.step(Vec4(500, -500, 10, NAN));
  const PlantTruth& t = exo.truth();
  EXPECT_EQ(t.tau_motor, Vec4(100, -100, 10, 0));
  EXPECT_EQ(t.motor_saturated, 0b1011);
}

TEST(SimulatedExo, HeelStrikesAtTheirPhasesAlternatingAtTheUsersCadence) {
  testing::TransparentWalker w(default_config(3, 0.2), paper_user_a());
  std::vector<double> left, right;
  Leg last = Leg::Left;
  for (int i = 0; i < 10000; ++i) {  // 30 s
    w.step();
    const PlantTruth& t = w.exo.truth();
    if (!t.heel_strike) continue;
    // Within one period of the crossing: left just after 0, right just after 0.5.
    const double since = t.heel_strike_leg == Leg::Left ? t.phase : t.phase - 0.5;
    EXPECT_GE(since, 0.0);
    EXPECT_LT(since, 0.003 * 1.5 * t.phase_rate + 1e-9);
    if (!left.empty() || !right.empty()) {
      EXPECT_NE(t.heel_strike_leg, last);
    }
    last = t.heel_strike_leg;
    (t.heel_strike_leg == Leg::Left ? left : right).push_back(t.heel_strike_time);
  }
  ASSERT_GE(left.size(), 10u);
  const double stride = (left.back() - left.front()) / static_cast<double>(left.size() - 1);
  EXPECT_NEAR(stride, paper_user_a().stride_time, 0.1 * paper_user_a().stride_time);
}

TEST(HeelStrikeImpact, StopsTheLandingFootAndRemovesEnergy) {
  SimulatedExo exo(default_config(), paper_user_a());
  model::ModelData data(exo.plant_model());
  const Vec5 q(0.02, 0.5, 0.1, -0.15, 0.2);  // left leg ahead, right behind
  const Vec5 qd(0.1, 0.3, -1.5, -0.6, 0.8);  // left knee extending into the landing
  const Vec4 rotor = exo.config().rotor_inertia;
  ImpactResult r;
  heel_strike_impact(exo.plant_model(), data, Support::RightStance, q, qd, rotor, r);
  model::PointKinematics before, after;
  model::swing_ankle(exo.plant_model(), data, Support::RightStance, q, qd, before);
  model::swing_ankle(exo.plant_model(), data, Support::RightStance, q, r.qd_after, after);
  EXPECT_GT(before.rd.norm(), 0.1);
  EXPECT_LT(after.rd.norm(), 1e-9);  // the landing ankle has stopped
  EXPECT_NEAR((r.ankle_velocity - before.rd).norm(), 0.0, 1e-12);
  EXPECT_NEAR((r.touchdown - before.r).norm(), 0.0, 1e-12);
  // Energy balance with the model's mass matrix plus rotors: the loss is what vanished.
  model::Dynamics d;
  model::compute_dynamics(exo.plant_model(), data, Support::RightStance, q, qd, d);
  model::Mat5 mb = d.M;
  mb.diagonal().tail<4>() += rotor;
  const double k0 = 0.5 * qd.dot(mb * qd), k1 = 0.5 * r.qd_after.dot(mb * r.qd_after);
  EXPECT_GT(r.energy_loss, 0.0);
  EXPECT_NEAR(k0 - k1, r.energy_loss, 1e-9 * k0);
  // The change is an impulse at the ankle: Mb (qd+ - qd) = J' lambda for some lambda.
  const Vec5 impulse = mb * (r.qd_after - qd);
  const Eigen::Vector2d lambda = (before.J * before.J.transpose()).ldlt().solve(before.J * impulse);
  EXPECT_LT((impulse - before.J.transpose() * lambda).norm(), 1e-9 * impulse.norm());
}

std::uint64_t trajectory_hash(std::uint64_t seed, int steps) {
  testing::TransparentWalker w(default_config(seed, 0.3), paper_user_b());
  testing::Hash h;
  for (int i = 0; i < steps; ++i) {
    w.step();
    h.add(w.exo.truth().q);
    h.add(w.exo.truth().qd);
    h.add(w.exo.sensors().strain_torque);
  }
  return h.h;
}

TEST(SimulatedExo, SameSeedSameTrajectoryOtherSeedAnother) {
  const auto a = trajectory_hash(17, 1500);
  EXPECT_EQ(a, trajectory_hash(17, 1500));
  EXPECT_NE(a, trajectory_hash(18, 1500));
}

TEST(SimulatedExo, SubstepsConverge) {
  // The substeps refine the stiff forces within a period: against 24 substeps, 6 are closer
  // than 3 (first order: about half the error), and 3 (the default) within a degree over 1 s.
  auto config = [](int substeps) {
    SimulatedExoConfig c = default_config(4);
    c.substeps = substeps;
    return c;
  };
  testing::TransparentWalker w3(config(3), paper_user_a()), w6(config(6), paper_user_a()),
      w24(config(24), paper_user_a());
  double e3 = 0, e6 = 0;
  for (int i = 0; i < 333; ++i) {
    w3.step();
    w6.step();
    w24.step();
    e3 = std::max(e3, (w3.exo.truth().q - w24.exo.truth().q).cwiseAbs().maxCoeff());
    e6 = std::max(e6, (w6.exo.truth().q - w24.exo.truth().q).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(e3, 1.0 * kDeg);
  EXPECT_LT(e6, 0.75 * e3);
}

TEST(SimulatedExo, BackpackPushAndImposedPitch) {
  testing::TransparentWalker w(default_config(6), paper_user_a());
  for (int i = 0; i < 300; ++i) w.step();
  double free_max = 0;
  for (int i = 0; i < 300; ++i) {
    w.step();
    free_max = std::max(free_max, std::abs(w.exo.truth().q[0]));
  }
  // A sustained forward push of 200 Nm against the user's balance (600 Nm/rad): about 19 deg.
  w.exo.set_backpack_torque(200);
  for (int i = 0; i < 600; ++i) w.step();
  EXPECT_GT(w.exo.truth().q[0], 200.0 / 600.0 - 0.1);
  w.exo.set_backpack_torque(0);
  for (int i = 0; i < 600; ++i) w.step();
  EXPECT_LT(std::abs(w.exo.truth().q[0]), free_max + 2 * kDeg);
  w.exo.impose_backpack_pitch(-0.35);
  for (int i = 0; i < 200; ++i) w.step();
  EXPECT_NEAR(w.exo.truth().q[0], -0.35, 0.03);
  // ...and the IMU reports it.
  const Eigen::Vector3d up = w.exo.sensors().imu_orientation * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(std::atan2(up.x(), up.z()), -0.35, 0.04);
  w.exo.release_backpack_pitch();
  for (int i = 0; i < 600; ++i) w.step();
  EXPECT_LT(std::abs(w.exo.truth().q[0]), free_max + 2 * kDeg);
}

TEST(SimulatedExo, GaugeFaultsAndButtonsReachTheSensors) {
  testing::TransparentWalker w(default_config(7), paper_user_a());
  for (int i = 0; i < 10; ++i) w.step();
  w.exo.stick_strain_gauge(0);
  w.exo.saturate_strain_gauge(3, false);
  w.exo.release_dead_man();
  w.exo.press_estop();
  w.step();
  const double held = w.exo.sensors().strain_torque[0];
  for (int i = 0; i < 100; ++i) {
    w.step();
    EXPECT_EQ(w.exo.sensors().strain_torque[0], held);
    EXPECT_EQ(w.exo.sensors().strain_torque[3], -w.exo.config().sensors.strain_limit);
  }
  EXPECT_FALSE(w.exo.sensors().buttons[static_cast<int>(Button::Green)]);
  EXPECT_TRUE(w.exo.sensors().buttons[static_cast<int>(Button::Red)]);
}

TEST(SimulatedExo, StandsUntilToldToWalk) {
  SimulatedExoConfig c = default_config(8);
  c.walking = false;
  testing::TransparentWalker w(c, paper_user_a());
  const double weight = w.exo.total_mass() * model::kGravity;
  for (int i = 0; i < 700; ++i) {
    w.step();
    const PlantTruth& t = w.exo.truth();
    ASSERT_FALSE(t.heel_strike);
    EXPECT_EQ(t.phase, 0.0);
    EXPECT_NEAR(t.foot_load[0], weight / 2, 1e-9);
  }
  EXPECT_LT(w.exo.truth().q.cwiseAbs().maxCoeff(), 5 * kDeg);
  EXPECT_GT(w.exo.sensors().foot_force[0], 100.0);  // both feet in contact
  EXPECT_GT(w.exo.sensors().foot_force[1], 100.0);
  w.exo.walker().set_walking(true);
  int strikes = 0;
  for (int i = 0; i < 4000; ++i) {
    w.step();
    strikes += w.exo.truth().heel_strike;
    ASSERT_TRUE(w.exo.truth().q.allFinite());
  }
  EXPECT_DOUBLE_EQ(w.exo.walker().onset(), 1.0);
  EXPECT_GE(strikes, 8);  // 12 s at 2.4 s per stride, the first one fading in
}

TEST(Walker, VisualReferenceOfTheOwnAnklePathLeavesThePatternAndAScaledOneMovesOneLeg) {
  // The displayed path from the user's own pattern through the model's forward kinematics:
  // tracking it must give back the pattern (inverse kinematics and refit are consistent).
  SimulatedExo exo(default_config(9), paper_user_a());
  model::ModelData data(exo.body_model());
  const GaitPattern pattern = gait_pattern(paper_user_a());
  VisualReference own, scaled;
  for (int i = 0; i < VisualReference::kSamples; ++i) {
    LegReference l;
    pattern.evaluate(static_cast<double>(i) / VisualReference::kSamples, l);
    model::PointKinematics p;
    model::ankle_from_hip(exo.body_model(), data, Leg::Left, Vec5(0, l.q[0], l.q[1], 0, 0),
                          Vec5::Zero(), p);
    own.ankle[i] = p.r;
  }
  // The paper's kind of reference: the path's displacements about its centre scaled up (here
  // 35 % horizontally, a longer step).
  Vec2 centre = Vec2::Zero();
  for (const Vec2& a : own.ankle) centre += a / VisualReference::kSamples;
  for (int i = 0; i < VisualReference::kSamples; ++i) {
    scaled.ankle[i] = own.ankle[i];
    scaled.ankle[i].x() = centre.x() + 1.35 * (own.ankle[i].x() - centre.x());
  }
  own.delay = 0;
  own.time_constant = 0.05;
  Walker& w = exo.walker();
  w.set_visual_reference(own);
  for (int i = 0; i < 200; ++i) exo.step(Vec4::Zero());
  EXPECT_NEAR(w.visual_weight(), 1.0, 1e-3);
  Vec5 q_ref, qd_ref;
  for (int i = 0; i < 100; ++i) {
    exo.step(Vec4::Zero());
    w.reference(q_ref, qd_ref);
    LegReference l;
    pattern.evaluate(w.phase(), l);
    EXPECT_NEAR(q_ref[1], l.q[0], 0.3 * kDeg);
    EXPECT_NEAR(q_ref[2], l.q[1], 0.3 * kDeg);
  }
  scaled.delay = 0;
  scaled.time_constant = 0.05;
  w.set_visual_reference(scaled);
  for (int i = 0; i < 200; ++i) exo.step(Vec4::Zero());
  double left_change = 0, right_change = 0;
  for (int i = 0; i < 800; ++i) {
    exo.step(Vec4::Zero());
    w.reference(q_ref, qd_ref);
    LegReference l, r;
    pattern.evaluate(w.phase(), l);
    pattern.evaluate(w.phase() - 0.5, r);
    left_change = std::max(left_change, std::abs(q_ref[1] - l.q[0]));
    right_change = std::max(right_change, std::abs(q_ref[3] - r.q[0]));
  }
  EXPECT_GT(left_change, 3 * kDeg);
  EXPECT_LT(right_change, 1e-9);
  VisualReference bad = own;
  bad.gain = 1.5;
  EXPECT_THROW(w.set_visual_reference(bad), std::invalid_argument);
  bad = own;
  bad.ankle[7] = Vec2(NAN, 0.0);
  try {
    w.set_visual_reference(bad);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ankle sample 7"), std::string::npos) << e.what();
  }
}

TEST(SimulatedExo, BadConfigurationIsRejectedWithTheField) {
  SimulatedExoConfig c = default_config();
  c.substeps = 0;
  try {
    SimulatedExo exo(c, paper_user_a());
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "simulated exo config: substeps must be in 1..100");
  }
  c = default_config();
  c.initial_phase = 1.0;
  EXPECT_THROW(SimulatedExo(c, paper_user_a()), std::invalid_argument);
  c = default_config();
  c.urdf = "/nonexistent/x2.urdf";
  EXPECT_THROW(SimulatedExo(c, paper_user_a()), model::ModelError);
  UserProfile u = paper_user_a();
  u.height = 3.0;
  EXPECT_THROW(SimulatedExo(default_config(), u), std::invalid_argument);
}

}  // namespace
}  // namespace exodyad::sim
