// Estimator + WECC in closed loop with a plant (the model integrated forward with rotor inertia,
// friction and sensor noise) and a simulated user who wears the exo with his body (Winter's
// segments) and drives a gait pattern with a PD controller, the exo hanging (the legs swing in
// the air). Walking on the ground, with balance and impacts, is the simulator's
// (tests/sim/test_wecc_dyad.cpp).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "control/state_estimator.hpp"
#include "control/wecc.hpp"
#include "plant.hpp"

namespace exodyad::control {
namespace {

using testing::Plant;
using testing::UserGains;

constexpr double kDt = 0.003;  // 333 Hz, the paper's rate

class WeccPlant : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    model::ModelParameters params;
    params.rotor_inertia = testing::kRotorInertia;
    model_ = model::ExoModel::load(testing::x2_urdf(), params).release();
    worn_ = model::ExoModel::load(
                testing::x2_urdf(),
                testing::user_body_parameters(model_->thigh_length(), model_->shank_length()))
                .release();
  }
  static void TearDownTestSuite() {
    delete model_;
    delete worn_;
    model_ = worn_ = nullptr;
  }
  static WeccConfig wecc_config() {
    WeccConfig c;
    c.rotor_inertia = model_->rotor_inertia();
    return c;
  }
  // The estimator told the plant's sensor noise (as the hardware description tells it the X2's).
  static EstimatorConfig estimator_config() {
    EstimatorConfig c;
    const testing::SensorNoise noise;
    c.joint_noise.position = noise.position;
    c.joint_noise.velocity = noise.velocity;
    c.pitch_noise.position = noise.pitch;
    c.pitch_noise.velocity = noise.gyro;
    return c;
  }
  // What WECC was before the Kalman filter, the incremental law and the torque metric.
  static void former_design(EstimatorConfig& e, WeccConfig& c) {
    e.kinematics = KinematicsMethod::kFilteredDifference;
    c.vmc_law = VmcLaw::kAbsolute;
    c.tracking_metric = TrackingMetric::kAcceleration;
    c.tracking_weight[0] = 0.1;
    c.friction.scale = 1.0;
    c.limits.velocity_max.setConstant(3.0);
  }
  static const model::ExoModel* model_;
  static const model::ExoModel* worn_;
};
const model::ExoModel* WeccPlant::model_ = nullptr;
const model::ExoModel* WeccPlant::worn_ = nullptr;

struct GaitResult {
  double joint_rms = 0.0;       // true interaction torque over the four joints, Nm
  double pitch_rms = 0.0;       // on the backpack (the user's trunk), Nm
  double worst_command = 0.0;   // max |motor torque|, Nm
  double command_change = 0.0;  // RMS of the command's change from tick to tick, Nm
  int infeasible_ticks = 0;
};

// Winter's pattern at a stride of 2.4 s (roughly 1.8-2.6 s at the paper's 0.8 km/h), both
// legs half a cycle apart, swung in the air; five strides, the first two dropped.
GaitResult air_gait(const model::ExoModel& model, const model::ExoModel& worn,
                    const EstimatorConfig& estimator_config, const WeccConfig* wecc_config,
                    double noise_scale, std::uint64_t seed) {
  const double stride = 2.4;
  const testing::GaitReference reference;
  Plant plant(model, worn, seed);
  plant.hanging = true;
  plant.noise_scale = noise_scale;
  StateEstimator estimator(model, estimator_config);
  std::unique_ptr<Wecc> wecc = wecc_config ? std::make_unique<Wecc>(*wecc_config) : nullptr;
  UserGains user;
  Vec5 q_ref = Vec5::Zero(), qd_ref = Vec5::Zero();
  auto references = [&](double t) {
    const double p = std::fmod(t / stride, 1.0), p2 = std::fmod(p + 0.5, 1.0);
    reference.evaluate(0, p, stride, q_ref[1], qd_ref[1], plant.qdd_ref[1]);
    reference.evaluate(1, p, stride, q_ref[2], qd_ref[2], plant.qdd_ref[2]);
    reference.evaluate(0, p2, stride, q_ref[3], qd_ref[3], plant.qdd_ref[3]);
    reference.evaluate(1, p2, stride, q_ref[4], qd_ref[4], plant.qdd_ref[4]);
  };
  references(0.0);
  plant.q = q_ref;
  plant.qd = qd_ref;
  GaitResult r;
  double sum_sq = 0.0, pitch_sq = 0.0, change_sq = 0.0;
  int samples = 0;
  Vec4 command = Vec4::Zero(), previous = Vec4::Zero();
  ExoState state;
  WeccOutput out;
  const double warm_up = 2 * stride, end = 5 * stride;
  for (double t = 0.0; t < end; t += kDt) {
    references(t);
    plant.advance(command, q_ref, qd_ref, user, Vec5::Zero(), kDt);
    estimator.step(plant.measure(), kDt, state);
    previous = command;
    if (wecc) {
      wecc->step(state, Vec5::Zero(), kDt, out);
      command = out.motor_torque;
      if (t > warm_up && !out.feasible) ++r.infeasible_ticks;
    }
    if (t > warm_up) {
      pitch_sq += plant.tau_user[0] * plant.tau_user[0];
      sum_sq += plant.tau_user.tail<4>().squaredNorm() / 4.0;
      change_sq += (command - previous).squaredNorm() / 4.0;
      ++samples;
      r.worst_command = std::max(r.worst_command, command.cwiseAbs().maxCoeff());
    }
  }
  r.joint_rms = std::sqrt(sum_sq / samples);
  r.pitch_rms = std::sqrt(pitch_sq / samples);
  r.command_change = std::sqrt(change_sq / samples);
  return r;
}

// Transparency: desired interaction torque zero. The user should feel far less of the exo (its
// inertia including 1.9 kg m^2 of rotor per joint, friction, gravity) than when it is unpowered.
TEST_F(WeccPlant, TransparencyKeepsInteractionTorqueSmallComparedWithTheUnpoweredExo) {
  const WeccConfig config = wecc_config();
  const GaitResult powered = air_gait(*model_, *worn_, estimator_config(), &config, 1.0, 1);
  const GaitResult unpowered = air_gait(*model_, *worn_, estimator_config(), nullptr, 1.0, 1);
  std::printf(
      "legs swinging, interaction torque RMS over the joints: transparent %.2f Nm, unpowered "
      "%.2f Nm; backpack %.2f vs %.2f Nm (max command %.1f Nm, %d infeasible ticks)\n",
      powered.joint_rms, unpowered.joint_rms, powered.pitch_rms, unpowered.pitch_rms,
      powered.worst_command, powered.infeasible_ticks);
  // Unpowered, the user accelerates the rotors (1.9 kg m^2 each) and drags the friction; half
  // the identified friction is compensated (WeccConfig), the torque feedback takes part of the
  // rest. (The backpack hangs from the frame here: its torque is the frame's, not compared.)
  EXPECT_GT(unpowered.joint_rms, 5.0);  // the comparison means something
  EXPECT_LT(powered.joint_rms, 0.35 * unpowered.joint_rms);
  EXPECT_EQ(powered.infeasible_ticks, 0);
  EXPECT_LE(powered.worst_command, config.limits.torque_max.maxCoeff() + 1e-9);
}

// Issue: with the sensors' noise (drive velocity 0.02 rad/s, strain 0.3 Nm, gyro 0.01 rad/s,
// encoder 1e-4 rad) the former design's command changed by ~9-11 Nm RMS from tick to tick (a
// velocity differentiated, multiplied by the stance inertia and the VMC's gain Mb / Mv; with the
// wearer's leg inertia in the loop it also oscillated). Now the Kalman filter's acceleration is
// multiplied only by the exo's own inertia.
TEST_F(WeccPlant, CommandNoiseIsAFractionOfTheFormerDesign) {
  EstimatorConfig former_estimator = estimator_config();
  WeccConfig former = wecc_config();
  former_design(former_estimator, former);
  const WeccConfig config = wecc_config();
  const GaitResult quiet = air_gait(*model_, *worn_, estimator_config(), &config, 0.0, 3);
  const GaitResult noisy = air_gait(*model_, *worn_, estimator_config(), &config, 1.0, 3);
  const GaitResult before = air_gait(*model_, *worn_, former_estimator, &former, 1.0, 3);
  std::printf(
      "command change per tick RMS: %.2f Nm with noise (%.2f without), former design %.2f Nm; "
      "interaction torque RMS %.2f vs %.2f Nm\n",
      noisy.command_change, quiet.command_change, before.command_change, noisy.joint_rms,
      before.joint_rms);
  EXPECT_LT(noisy.command_change, 2.0);
  EXPECT_LT(noisy.command_change, before.command_change / 3.0);
  EXPECT_LT(noisy.joint_rms, before.joint_rms);
}

// Hanging exo, the user moving the left hip slowly through +-0.4 rad around the spring's rest
// angle; WECC renders tau_int_desired = K (q - q_rest) at the left hip and zero elsewhere. The
// stiffness the user feels is the slope of the true interaction torque against the angle.
double rendered_stiffness(const model::ExoModel& model, const model::ExoModel& worn,
                          const EstimatorConfig& estimator_config, const WeccConfig& config,
                          double k, std::uint64_t seed) {
  Plant plant(model, worn, seed);
  plant.hanging = true;
  StateEstimator estimator(model, estimator_config);
  Wecc wecc(config);
  UserGains user;
  const double rest = 0.2, amplitude = 0.4, freq = 0.25;
  Vec5 q_ref(0.0, rest, 0.3, 0.2, 0.3), qd_ref = Vec5::Zero();
  plant.q = q_ref;
  Vec4 command = Vec4::Zero();
  ExoState state;
  WeccOutput out;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (double t = 0.0; t < 12.0; t += kDt) {
    const double w = 2 * std::numbers::pi * freq;
    q_ref[1] = rest + amplitude * std::sin(w * t);
    qd_ref[1] = amplitude * w * std::cos(w * t);
    plant.qdd_ref[1] = -amplitude * w * w * std::sin(w * t);
    plant.advance(command, q_ref, qd_ref, user, Vec5::Zero(), kDt);
    estimator.step(plant.measure(), kDt, state);
    Vec5 desired = Vec5::Zero();
    desired[1] = k * (state.q[1] - rest);
    wecc.step(state, desired, kDt, out);
    command = out.motor_torque;
    if (t > 4.0) {  // two full periods of the slow motion after settling
      const double x = plant.q[1] - rest, y = plant.tau_user[1];
      sx += x;
      sy += y;
      sxx += x * x;
      sxy += x * y;
      ++n;
    }
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

TEST_F(WeccPlant, VirtualSpringIsRenderedWithinTenPercent) {
  for (double k : {20.0, 60.0}) {
    const double measured =
        rendered_stiffness(*model_, *worn_, estimator_config(), wecc_config(), k, 2);
    std::printf("virtual spring: commanded %.1f Nm/rad, rendered %.2f Nm/rad\n", k, measured);
    EXPECT_NEAR(measured, k, 0.1 * k);
  }
}

}  // namespace
}  // namespace exodyad::control
