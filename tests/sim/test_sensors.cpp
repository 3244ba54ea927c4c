// The sensor models: quantization in drive units, the strain gauges' offset and noise, faults,
// buttons, the IMU's convention (the control layer's), the foot sensors' raw units.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/sensors.hpp"

namespace exodyad::sim {
namespace {

SensedTruth walking_truth(int i) {
  SensedTruth t;
  t.time = 0.003 * i;
  const double s = std::sin(0.01 * i);
  t.q << 0.05 * s, 0.4 * s, 0.6 + 0.5 * s, -0.3 * s, 0.3 - 0.2 * s;
  t.qd << 0.1, 1.1 * s, -2.0 * s, 0.7, 1.5;
  t.tau_motor << 12.3456 * s, -7.0, 33.3, 0.01;
  t.tau_strain << 10.0 * s, -6.5, 30.0, 0.0;
  t.foot_load = {900.0 * (s > 0), 900.0 * (s <= 0)};
  return t;
}

bool multiple_of(double x, double unit) {
  const double n = x / unit;
  return std::abs(n - std::round(n)) < 1e-6;
}

TEST(Sensors, ValuesAreMultiplesOfTheirDriveUnits) {
  SensorModel m(SensorConfig{}, 1);
  SimulatedSensors s;
  const double cpr = 250880.0 / (M_PI / 2);  // 250880 counts per 90 deg
  for (int i = 0; i < 200; ++i) {
    const SensedTruth t = walking_truth(i);
    m.sample(t, s);
    for (int j = 0; j < 4; ++j) {
      EXPECT_TRUE(multiple_of(s.joint_position[j], 1.0 / cpr));
      EXPECT_NEAR(s.joint_position[j], t.q[j + 1], 0.5 / cpr);
      EXPECT_TRUE(multiple_of(s.joint_velocity[j], 0.1 / cpr));
      EXPECT_TRUE(multiple_of(s.motor_torque[j], 0.03908));
      EXPECT_NEAR(s.motor_torque[j], t.tau_motor[j], 0.03908 / 2 + 1e-12);
      EXPECT_TRUE(multiple_of(s.strain_torque[j], m.config().strain_resolution[j]));
    }
    EXPECT_EQ(s.time, t.time);
  }
}

TEST(Sensors, StrainGaugesCarryAnOffsetToZeroAndNoise) {
  SensorConfig c;
  SensorModel m(c, 99);
  SimulatedSensors s;
  Vec4 sum = Vec4::Zero(), sum2 = Vec4::Zero();
  constexpr int kN = 4000;
  for (int i = 0; i < kN; ++i) {
    const SensedTruth t = walking_truth(i);
    m.sample(t, s);
    const Vec4 e = s.strain_torque - t.tau_strain;
    sum += e;
    sum2 += e.cwiseProduct(e);
  }
  const Vec4 mean = sum / kN;
  for (int j = 0; j < 4; ++j) {
    EXPECT_LE(std::abs(m.strain_offset()[j]), c.strain_offset_spread);
    // Mean error = the offset (std error of the mean about 0.5 / sqrt(4000) = 0.008 Nm; the
    // quantization adds at most half a unit of bias in the worst case).
    EXPECT_NEAR(mean[j], m.strain_offset()[j], 0.03 + c.strain_resolution[j] / 2);
    // Spread: the noise (0.5 Nm) and the uniform quantization error (unit^2 / 12).
    const double var = sum2[j] / kN - mean[j] * mean[j];
    const double expected =
        c.strain_noise * c.strain_noise + std::pow(c.strain_resolution[j], 2) / 12;
    EXPECT_NEAR(std::sqrt(var), std::sqrt(expected), 0.1 * std::sqrt(expected));
  }
  // Another seed, other offsets.
  SensorModel other(c, 100);
  EXPECT_NE(other.strain_offset(), m.strain_offset());
}

TEST(Sensors, StuckAndSaturatedGauges) {
  SensorConfig c;
  SensorModel m(c, 3);
  SimulatedSensors s;
  m.sample(walking_truth(0), s);
  m.sample(walking_truth(1), s);
  const double held = s.strain_torque[2];
  m.set_gauge_fault(2, GaugeFault::Stuck);
  m.set_gauge_fault(1, GaugeFault::Saturated, false);
  bool other_moves = false;
  const double first_hip = s.strain_torque[0];
  for (int i = 2; i < 50; ++i) {
    m.sample(walking_truth(i), s);
    EXPECT_EQ(s.strain_torque[2], held);
    EXPECT_EQ(s.strain_torque[1], -c.strain_limit);
    other_moves = other_moves || s.strain_torque[0] != first_hip;
  }
  EXPECT_TRUE(other_moves);
  m.set_gauge_fault(2, GaugeFault::None);
  bool moves = false;
  for (int i = 50; i < 60; ++i) {
    m.sample(walking_truth(i), s);
    moves = moves || s.strain_torque[2] != held;
  }
  EXPECT_TRUE(moves);
  EXPECT_THROW(m.set_gauge_fault(4, GaugeFault::Stuck), std::invalid_argument);
}

TEST(Sensors, ReadingsSaturateAtTheGaugeRange) {
  SensorConfig c;
  c.strain_limit = 20;
  SensorModel m(c, 3);
  SimulatedSensors s;
  SensedTruth t = walking_truth(0);
  t.tau_strain << 100, -100, 5, 0;
  m.sample(t, s);
  EXPECT_EQ(s.strain_torque[0], 20);
  EXPECT_EQ(s.strain_torque[1], -20);
}

TEST(Sensors, ButtonsDefaultToDeadManHeld) {
  SensorModel m(SensorConfig{}, 3);
  SimulatedSensors s;
  m.sample(walking_truth(0), s);
  EXPECT_TRUE(s.buttons[static_cast<int>(Button::Green)]);
  EXPECT_FALSE(s.buttons[static_cast<int>(Button::Red)]);
  EXPECT_FALSE(s.buttons[static_cast<int>(Button::Blue)]);
  EXPECT_FALSE(s.buttons[static_cast<int>(Button::Yellow)]);
  m.set_button(Button::Green, false);
  m.set_button(Button::Red, true);
  m.sample(walking_truth(1), s);
  EXPECT_FALSE(s.buttons[static_cast<int>(Button::Green)]);
  EXPECT_TRUE(s.buttons[static_cast<int>(Button::Red)]);
}

TEST(Sensors, ImuFollowsTheControlLayersConvention) {
  // control/imu.hpp: the quaternion rotates backpack vectors (x forward, y left, z up) into a
  // z-up world frame; positive pitch = leaning forward = a positive rotation about y, which
  // turns the trunk's up axis toward +x.
  SensorConfig c;
  c.imu_pitch_noise = 0;
  c.imu_gyro_noise = 0;
  SensorModel m(c, 3);
  SimulatedSensors s;
  SensedTruth t = walking_truth(0);
  t.q[0] = 0.3;
  t.qd[0] = -0.7;
  m.sample(t, s);
  const Eigen::Vector3d up = s.imu_orientation * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(up.x(), std::sin(0.3), 1e-12);
  EXPECT_NEAR(up.z(), std::cos(0.3), 1e-12);
  EXPECT_NEAR(up.y(), 0.0, 1e-12);
  EXPECT_NEAR(s.imu_gyro.y(), -0.7, 1e-12);
  EXPECT_NEAR(s.imu_orientation.norm(), 1.0, 1e-12);
}

TEST(Sensors, FootSensorsInRawUnitsAboveTheContactThresholdWhenLoaded) {
  SensorModel m(SensorConfig{}, 5);
  SimulatedSensors s;
  for (int i = 0; i < 500; ++i) {
    const SensedTruth t = walking_truth(i);
    m.sample(t, s);
    for (int f = 0; f < 2; ++f) {
      EXPECT_GE(s.foot_force[f], 0.0);
      EXPECT_EQ(s.foot_force[f], std::round(s.foot_force[f]));
      if (t.foot_load[f] > 0) {
        EXPECT_GT(s.foot_force[f], 100.0);          // CORC's contact threshold
        EXPECT_NEAR(s.foot_force[f], 900.0, 30.0);  // 1 raw unit per N, 5 units of noise
      } else {
        EXPECT_LT(s.foot_force[f], 100.0);
      }
    }
  }
}

TEST(Sensors, BadConfigurationNamesTheField) {
  SensorConfig c;
  c.strain_resolution[2] = 0;
  try {
    SensorModel m(c, 1);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "sensor config: strain_resolution must be finite and > 0 for every joint");
  }
}

}  // namespace
}  // namespace exodyad::sim
