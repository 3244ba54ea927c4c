#include "sim/sensors.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace exodyad::sim {
namespace {

double quantize(double x, double unit) { return std::round(x / unit) * unit; }

void require(bool ok, const char* field, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("sensor config: ") + field + " " + what);
}

}  // namespace

void SensorConfig::validate() const {
  require(encoder_counts_per_rad > 0 && std::isfinite(encoder_counts_per_rad),
          "encoder_counts_per_rad", "must be finite and > 0");
  require(velocity_unit > 0 && std::isfinite(velocity_unit), "velocity_unit",
          "must be finite and > 0");
  require(velocity_noise >= 0, "velocity_noise", "must be >= 0");
  require(motor_torque_unit > 0 && std::isfinite(motor_torque_unit), "motor_torque_unit",
          "must be finite and > 0");
  require((strain_resolution.array() > 0).all() && strain_resolution.allFinite(),
          "strain_resolution", "must be finite and > 0 for every joint");
  require(strain_noise >= 0, "strain_noise", "must be >= 0");
  require(strain_offset_spread >= 0, "strain_offset_spread", "must be >= 0");
  require(strain_limit > 0, "strain_limit", "must be > 0");
  require(strain_offset.allFinite(), "strain_offset", "must be finite");
  require(encoder_offset.allFinite() && (encoder_offset.array().abs() < 1e9).all(),
          "encoder_offset", "must be finite and within +-1e9 counts");
  require(foot_raw_per_newton > 0, "foot_raw_per_newton", "must be > 0");
  require(foot_noise >= 0, "foot_noise", "must be >= 0");
  require(imu_pitch_noise >= 0, "imu_pitch_noise", "must be >= 0");
  require(imu_gyro_noise >= 0, "imu_gyro_noise", "must be >= 0");
  require(std::isfinite(imu_pitch_offset), "imu_pitch_offset", "must be finite");
}

SensorModel::SensorModel(const SensorConfig& config, std::uint64_t seed)
    : config_(config), rng_(seed) {
  config_.validate();
  for (int j = 0; j < 4; ++j) {
    strain_offset_[j] = rng_.uniform(-config_.strain_offset_spread, config_.strain_offset_spread) +
                        config_.strain_offset[j];
    if (config_.strain_stuck[j] != 0) gauge_fault_[j] = GaugeFault::Stuck;
  }
}

void SensorModel::set_gauge_fault(int joint, GaugeFault fault, bool positive) {
  if (joint < 0 || joint > 3) {
    throw std::invalid_argument("strain gauge fault: joint must be 0..3 (got " +
                                std::to_string(joint) + ")");
  }
  gauge_fault_[joint] = fault;
  saturate_positive_[joint] = positive;
}

void SensorModel::sample(const SensedTruth& t, SimulatedSensors& out) {
  const SensorConfig& c = config_;
  out.time = t.time;
  const double position_unit = 1.0 / c.encoder_counts_per_rad;
  const double velocity_unit = c.velocity_unit / c.encoder_counts_per_rad;
  for (int j = 0; j < 4; ++j) {
    out.joint_position[j] = quantize(t.q[j + 1], position_unit);
    out.joint_velocity[j] = quantize(t.qd[j + 1] + c.velocity_noise * rng_.normal(), velocity_unit);
    out.motor_torque[j] = quantize(t.tau_motor[j], c.motor_torque_unit);
    const double raw = t.tau_strain[j] + strain_offset_[j] + c.strain_noise * rng_.normal();
    double reading =
        std::clamp(quantize(raw, c.strain_resolution[j]), -c.strain_limit, c.strain_limit);
    switch (gauge_fault_[j]) {
      case GaugeFault::None:
        break;
      case GaugeFault::Stuck:
        reading = last_strain_[j];
        break;
      case GaugeFault::Saturated:
        reading = saturate_positive_[j] ? c.strain_limit : -c.strain_limit;
        break;
    }
    out.strain_torque[j] = reading;
    last_strain_[j] = reading;
  }
  for (int f = 0; f < 2; ++f) {
    out.foot_force[f] = std::max(
        0.0, std::round(t.foot_load[f] * c.foot_raw_per_newton + c.foot_noise * rng_.normal()));
  }
  const double pitch = t.q[0] + c.imu_pitch_offset + c.imu_pitch_noise * rng_.normal();
  out.imu_orientation = Eigen::Quaterniond(Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()));
  out.imu_gyro =
      Eigen::Vector3d(c.imu_gyro_noise * rng_.normal(), t.qd[0] + c.imu_gyro_noise * rng_.normal(),
                      c.imu_gyro_noise * rng_.normal());
  out.buttons = buttons_;
}

}  // namespace exodyad::sim
