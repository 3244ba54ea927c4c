#include "control/state_estimator.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace exodyad::control {

void EstimatorConfig::validate() const {
  auto check_cutoff = [](const char* field, double hz) {
    if (!(hz > 0.0) || !std::isfinite(hz)) {
      throw std::invalid_argument(std::string("EstimatorConfig.") + field +
                                  ": must be a positive frequency in Hz (got " +
                                  std::to_string(hz) + ")");
    }
  };
  check_cutoff("velocity_cutoff_hz", velocity_cutoff_hz);
  check_cutoff("acceleration_cutoff_hz", acceleration_cutoff_hz);
  check_cutoff("interaction_cutoff_hz", interaction_cutoff_hz);
  check_cutoff("pitch_torque_cutoff_hz", pitch_torque_cutoff_hz);
  if (!(impulse_hold_max >= 0.0 && impulse_hold_max <= 1.0)) {
    throw std::invalid_argument("EstimatorConfig.impulse_hold_max: must be 0..1 s (got " +
                                std::to_string(impulse_hold_max) + ")");
  }
  if (!std::isfinite(imu.pitch_offset)) {
    throw std::invalid_argument("EstimatorConfig.imu.pitch_offset: must be finite (rad)");
  }
  if (std::abs(imu.backpack_in_imu.norm() - 1.0) > 1e-6) {
    throw std::invalid_argument(
        "EstimatorConfig.imu.backpack_in_imu: must be a unit quaternion (a rotation)");
  }
  joint_noise.validate("EstimatorConfig.joint_noise");
  pitch_noise.validate("EstimatorConfig.pitch_noise");
  gait.validate();
}

namespace {
double first_order_gain(double cutoff_hz, double dt) {
  return 1.0 - std::exp(-2.0 * std::numbers::pi * cutoff_hz * dt);
}
std::array<KinematicChannelNoise, 5> channel_noise(const EstimatorConfig& c) {
  return {c.pitch_noise, c.joint_noise, c.joint_noise, c.joint_noise, c.joint_noise};
}
}  // namespace

StateEstimator::StateEstimator(const model::ExoModel& model, const EstimatorConfig& config)
    : model_(model),
      data_(model),
      config_((config.validate(), config)),
      gait_(config.gait),
      kalman_(channel_noise(config)),
      velocity_(config.velocity_cutoff_hz),
      acceleration_(config.acceleration_cutoff_hz),
      strain_(config.velocity_cutoff_hz),
      interaction_(config.interaction_cutoff_hz) {}

void StateEstimator::reset() {
  gait_.reset();
  kalman_.reset();
  velocity_.reset();
  acceleration_.reset();
  strain_.reset();
  interaction_.reset();
  pitch_ = pitch_rate_ = pitch_torque_ = 0.0;
  primed_ = false;
  last_ = ExoState{};
  skipped_ = 0.0;
  held_ = 0.0;
}

void StateEstimator::step(const ExoMeasurement& m, double dt_given, ExoState& out) {
  if (!(dt_given > 0.0) || !std::isfinite(dt_given)) {
    out = last_;
    out.valid = false;
    out.gait.heel_strike = false;
    return;
  }
  if (!m.q_joint.allFinite() || !m.qd_joint.allFinite() || !m.tau_strain.allFinite()) {
    // The filters stay untouched, so the next step must span this period too: stepped by one
    // period after a lost frame, the Kalman filter would read the encoder's two periods of
    // travel as one, a spurious acceleration of about qd / dt (300 rad/s^2 at 1 rad/s) that
    // WECC then pushes with, up to the torque limit and beyond the strain gauges' range.
    skipped_ += dt_given;
    out = last_;
    out.valid = false;
    out.gait.heel_strike = false;
    return;
  }
  const double dt = dt_given + skipped_;
  skipped_ = 0.0;
  const BackpackPitch imu = backpack_pitch(config_.imu, m.imu_orientation, m.imu_gyro);
  if (imu.valid) {
    pitch_ = imu.pitch;
    pitch_rate_ = imu.rate;
  }

  Vec5 q_raw, qd_raw;
  q_raw[0] = pitch_;
  q_raw.tail<4>() = m.q_joint;
  qd_raw[0] = pitch_rate_;
  qd_raw.tail<4>() = m.qd_joint;
  const bool kalman = config_.kinematics == KinematicsMethod::kKalman;
  Vec5 qdd_raw;
  if (kalman) {
    kalman_.step(q_raw, qd_raw, dt, imu.valid ? 0x1fu : 0x1eu);
    out.q = kalman_.position();
    out.q.tail<4>() = m.q_joint;  // the encoder itself is better than its estimate
    out.qd = kalman_.velocity();
    qdd_raw = kalman_.acceleration();
  } else {
    out.q = q_raw;
    out.qd = velocity_.step(qd_raw, dt);
    qdd_raw = primed_ ? Vec5((out.qd - qd_previous_) / dt) : Vec5::Zero();
    qd_previous_ = out.qd;
    out.qdd = acceleration_.step(qdd_raw, dt);
  }

  gait_.step(m.foot_force, dt, out.gait);
  if (out.gait.contact == model::Contact::Flying && config_.flying_model == FlyingModel::kHanging) {
    model::compute_dynamics(model_, data_, model::Support::Hanging, out.q, out.qd, out.dynamics);
  } else {
    model::compute_blended_dynamics(model_, data_, out.gait.stance_factor, out.q, out.qd,
                                    out.dynamics);
  }
  const model::Dynamics& d = out.dynamics;
  if (!kalman) {
    Vec5 raw = d.M * qdd_raw + d.Cqd + d.g;
    raw.tail<4>() -= strain_.step(m.tau_strain, dt);
    out.tau_int = interaction_.step(raw, dt);
  } else if (kalman_.any_impulse() && interaction_.primed() &&
             held_ + dt <= config_.impulse_hold_max) {
    // An impact (ground, end stop): its velocity step is not the wearer's torque.
    held_ += dt;
    out.qdd = last_.qdd;
    out.tau_int = interaction_.step(interaction_.value(), dt);
  } else {
    if (!kalman_.any_impulse()) held_ = 0.0;
    // The unactuated pitch: the wearer's torque on the backpack from the pitch row with the
    // gyro's acceleration, slowly filtered; then the pitch acceleration from the same row with
    // that torque and the encoders' joint accelerations.
    const double raw_pitch = d.M.row(0).dot(qdd_raw) + d.Cqd[0] + d.g[0];
    pitch_torque_ = primed_ ? pitch_torque_ + first_order_gain(config_.pitch_torque_cutoff_hz, dt) *
                                                  (raw_pitch - pitch_torque_)
                            : raw_pitch;
    qdd_raw[0] = (pitch_torque_ - d.Cqd[0] - d.g[0] - d.M.row(0).tail<4>().dot(qdd_raw.tail<4>())) /
                 d.M(0, 0);
    out.qdd = qdd_raw;
    Vec5 raw = d.M * qdd_raw + d.Cqd + d.g;
    raw.tail<4>() -= m.tau_strain;
    out.tau_int = interaction_.step(raw, dt);
  }
  out.imu_valid = imu.valid;
  out.valid = out.tau_int.allFinite() && out.dynamics.M.allFinite();
  primed_ = true;
  last_ = out;
}

}  // namespace exodyad::control
