#pragma once
// What one simulated X2 reports each control period, in SI with the imperfections of the real
// sensors (docs/hardware.md): drive encoders and velocities quantized in drive units, the drives'
// torque actual, strain gauges with noise, quantization and an offset error the engine must zero
// at start-up, foot sensors in raw units, the backpack IMU with noise, the handle's buttons.
// X2Nodes (x2_nodes.hpp) turns these into CANopen objects with the hardware description's signs and
// scales; every quantized value here is an exact multiple of its drive unit.
//
// Signs are anatomical (flexion positive); the drive's own sign (knee flexion negative) is the
// hardware description's, applied by X2Nodes.
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <numbers>

#include "model/types.hpp"
#include "sim/rng.hpp"

namespace exodyad::sim {

using model::Vec4;
using model::Vec5;

// The handle's buttons (CORC FourierHandle: node 9, red = 0, blue = 1, yellow = 2, green = 3; green
// is the dead-man switch, red the e-stop).
enum class Button : std::uint8_t { Red = 0, Blue = 1, Yellow = 2, Green = 3 };

struct SensorConfig {
  // Encoder: 250880 counts per 90 deg at the joint (8192 counts/rev x 122.5).
  double encoder_counts_per_rad = 250880.0 / (std::numbers::pi / 2);
  double velocity_unit = 0.1;     // counts/s per drive velocity unit
  double velocity_noise = 0.002;  // rad/s, std of the drive's velocity estimate (uncertain)
  // Torque actual: 1/1000 of the rated 0.319 Nm x 122.5 = 39.08 Nm at the joint.
  double motor_torque_unit = 0.03908;  // Nm
  // Strain gauges: torque = (raw - offset) x scale, |scale| per joint (CORC's x2 configuration), so
  // a reading is a multiple of |scale|. The true offset differs from the default 1500 raw by an
  // error drawn per gauge from the seed, uniform within +-strain_offset_spread (Nm at the joint).
  Vec4 strain_resolution = Vec4(0.324, 0.1326, 0.326, 0.137);  // Nm per raw unit
  double strain_noise = 0.5;                                   // Nm, std (uncertain)
  double strain_offset_spread = 5.0;                           // Nm (uncertain)
  double strain_limit = 150.0;  // Nm, the gauge amplifier's range (uncertain)
  // Known parts of the devices' calibration, what `exodyad calibrate` must recover: each gauge's
  // offset error (Nm at the joint, added to the drawn one), each drive's counts at anatomical
  // zero beyond the description's offset_counts, and gauges stuck from power-on (nonzero: the
  // gauge repeats one reading).
  Vec4 strain_offset = Vec4::Zero();   // Nm
  Vec4 encoder_offset = Vec4::Zero();  // counts
  Vec4 strain_stuck = Vec4::Zero();
  // Foot sensors: raw units per newton of vertical load, so that CORC's contact threshold of
  // 100 raw units is about 100 N (uncertain), plus noise; never negative.
  double foot_raw_per_newton = 1.0;
  double foot_noise = 5.0;  // raw units, std
  // Backpack IMU (Technaid): orientation noise about the lateral axis, gyro noise per axis, a
  // mounting offset of the pitch.
  double imu_pitch_noise = 0.003;  // rad, std
  double imu_gyro_noise = 0.005;   // rad/s, std
  double imu_pitch_offset = 0.0;   // rad

  void validate() const;  // throws std::invalid_argument naming the field
};

struct SimulatedSensors {
  double time = 0;                     // s, at the end of the period (the SYNC)
  Vec4 joint_position = Vec4::Zero();  // rad, multiple of 1 / encoder_counts_per_rad
  Vec4 joint_velocity = Vec4::Zero();  // rad/s, multiple of velocity_unit / encoder_counts_per_rad
  Vec4 motor_torque = Vec4::Zero();    // Nm, the drives' torque actual, multiple of the unit
  Vec4 strain_torque = Vec4::Zero();   // Nm, calibrated with the DEFAULT offset (offset error in)
  std::array<double, 2> foot_force{};  // raw units, [left, right]
  // Rotates backpack-frame vectors (x forward, y left, z up) into a gravity-aligned world frame
  // (z up): a rotation by pitch about y (control/imu.hpp's convention, identity mounting).
  Eigen::Quaterniond imu_orientation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d imu_gyro = Eigen::Vector3d::Zero();  // rad/s, backpack frame
  std::array<bool, 4> buttons{};                       // pressed, indexed by Button
};

// The true quantities the sensors see.
struct SensedTruth {
  double time = 0;
  Vec5 q = Vec5::Zero(), qd = Vec5::Zero();
  Vec4 tau_motor = Vec4::Zero();      // applied by the drive (after saturation)
  Vec4 tau_strain = Vec4::Zero();     // transmitted from drive to link
  std::array<double, 2> foot_load{};  // N, vertical
};

enum class GaugeFault : std::uint8_t { None, Stuck, Saturated };

class SensorModel {
 public:
  SensorModel(const SensorConfig& config, std::uint64_t seed);

  void sample(const SensedTruth& truth, SimulatedSensors& out);

  // Fault injection (exodyad-safety(7)). A stuck gauge repeats its last reading; a saturated one
  // reads +-strain_limit. Buttons default to: green (dead-man) held, the others released.
  void set_gauge_fault(int joint, GaugeFault fault, bool positive = true);
  void set_button(Button button, bool pressed) { buttons_[static_cast<int>(button)] = pressed; }
  bool button(Button button) const { return buttons_[static_cast<int>(button)]; }
  // The gauges' offset errors (Nm) drawn at construction: what start-up zeroing must find.
  const Vec4& strain_offset() const { return strain_offset_; }
  const SensorConfig& config() const { return config_; }

 private:
  SensorConfig config_;
  Rng rng_;
  Vec4 strain_offset_ = Vec4::Zero();
  Vec4 last_strain_ = Vec4::Zero();
  std::array<GaugeFault, 4> gauge_fault_{};
  std::array<bool, 4> saturate_positive_{};
  std::array<bool, 4> buttons_{false, false, false, true};
};

}  // namespace exodyad::sim
