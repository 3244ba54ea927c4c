// Unit conversions against the X2's numbers (docs/hardware.md) worked out by hand:
//   250880 counts = 90 deg (8192 counts/rev x 122.5), hips +1, knees -1;
//   velocity unit 0.1 counts/s; torque unit 0.319 Nm x 122.5 / 1000 = 0.0390775 Nm;
//   strain torque = (raw - 1500) x scale.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "devices/units.hpp"

namespace exodyad::devices {
namespace {

constexpr double kPi = std::numbers::pi;

struct Units : ::testing::Test {
  X2Config hw;
  const DriveMapping& hip = hw.drives[0];
  const DriveMapping& knee = hw.drives[1];
};

TEST_F(Units, DefaultSignsAreCorcs) {
  EXPECT_EQ(hw.drives[0].sign, 1);
  EXPECT_EQ(hw.drives[1].sign, -1);
  EXPECT_EQ(hw.drives[2].sign, 1);
  EXPECT_EQ(hw.drives[3].sign, -1);
}

TEST_F(Units, NinetyDegreesIs250880Counts) {
  // 8192 * 122.5 / (2 pi) = 1003520 / 6.2831853... = 159715.17 counts/rad ("about 159715").
  EXPECT_NEAR(hip.counts_per_rad(), 159715.17, 0.01);
  EXPECT_NEAR(counts_to_rad(250880, hip), kPi / 2, 1e-12);
  EXPECT_EQ(rad_to_counts(kPi / 2, hip), 250880);
  // Knee flexion is negative at the drive.
  EXPECT_EQ(rad_to_counts(kPi / 2, knee), -250880);
  EXPECT_NEAR(counts_to_rad(-250880, knee), kPi / 2, 1e-12);
  EXPECT_NEAR(counts_to_rad(250880, knee), -kPi / 2, 1e-12);
}

TEST_F(Units, OffsetIsTheCountAtAnatomicalZero) {
  DriveMapping m = knee;
  m.offset_counts = 12345;
  EXPECT_DOUBLE_EQ(counts_to_rad(12345, m), 0.0);
  // 45 deg of knee flexion: 125440 counts below the offset.
  EXPECT_EQ(rad_to_counts(kPi / 4, m), 12345 - 125440);
}

TEST_F(Units, VelocityUnitIsATenthOfACountPerSecond) {
  // 1 rad/s = 159715.17 counts/s = 1597151.7 units -> 1597152.
  EXPECT_EQ(rad_s_to_velocity_units(1.0, hip), 1597152);
  EXPECT_EQ(rad_s_to_velocity_units(1.0, knee), -1597152);
  // 10 units = 1 count/s.
  EXPECT_NEAR(velocity_units_to_rad_s(10, hip), 1.0 / 159715.1684915788, 1e-15);
  EXPECT_NEAR(velocity_units_to_rad_s(-10, knee), 1.0 / 159715.1684915788, 1e-15);
}

TEST_F(Units, TorqueUnitIsAThousandthOfRated) {
  EXPECT_NEAR(hip.torque_unit(), 0.0390775, 1e-12);
  // +10 Nm knee flexion: -10 / 0.0390775 = -255.9 -> -256 units at the drive.
  EXPECT_EQ(nm_to_torque_units(10.0, knee), -256);
  EXPECT_EQ(nm_to_torque_units(10.0, hip), 256);
  EXPECT_NEAR(torque_units_to_nm(-256, knee), 256 * 0.0390775, 1e-12);
  EXPECT_NEAR(torque_units_to_nm(1000, hip), 39.0775, 1e-12);
}

TEST_F(Units, TorqueSaturatesToInt16AndNonFiniteIsZero) {
  // 2000 Nm = 51180 units, beyond int16.
  EXPECT_EQ(nm_to_torque_units(2000.0, hip), 32767);
  EXPECT_EQ(nm_to_torque_units(2000.0, knee), -32768);
  EXPECT_EQ(nm_to_torque_units(-2000.0, hip), -32768);
  EXPECT_EQ(nm_to_torque_units(std::numeric_limits<double>::quiet_NaN(), hip), 0);
  EXPECT_EQ(nm_to_torque_units(std::numeric_limits<double>::infinity(), hip), 0);
  EXPECT_EQ(rad_to_counts(std::numeric_limits<double>::quiet_NaN(), hip), 0);
  EXPECT_EQ(rad_to_counts(1e9, hip), std::numeric_limits<std::int32_t>::max());
}

TEST_F(Units, TorqueLimitRoundsDown) {
  // 100 Nm / 0.0390775 = 2559.02 -> 2559 (99.9993 Nm, never more than asked).
  EXPECT_EQ(nm_to_torque_limit(100.0, hip), 2559);
  EXPECT_LE(2559 * hip.torque_unit(), 100.0);
  EXPECT_EQ(nm_to_torque_limit(0.0, hip), 0);
  EXPECT_EQ(nm_to_torque_limit(1e6, hip), 65535);
}

TEST_F(Units, StrainGaugeCalibration) {
  // Left hip: scale -0.324 Nm/unit, offset 1500: raw 1600 -> -32.4 Nm.
  EXPECT_NEAR(strain_raw_to_nm(1600, hw.strain[0]), -32.4, 1e-12);
  EXPECT_EQ(nm_to_strain_raw(-32.4, hw.strain[0]), 1600);
  // Right hip: +0.326: raw 1490 -> -3.26 Nm.
  EXPECT_NEAR(strain_raw_to_nm(1490, hw.strain[2]), -3.26, 1e-12);
  // A zeroed offset replaces the nominal one.
  EXPECT_NEAR(strain_raw_to_nm(1600, 1550.5, -0.1326), -6.5637, 1e-12);
}

TEST_F(Units, RoundTripsWithinHalfAUnit) {
  for (int j = 0; j < kJoints; ++j) {
    const DriveMapping& m = hw.drives[j];
    for (double a = -0.7; a <= 2.1; a += 0.0137) {
      EXPECT_NEAR(counts_to_rad(rad_to_counts(a, m), m), a, 0.5 / m.counts_per_rad());
      EXPECT_NEAR(velocity_units_to_rad_s(rad_s_to_velocity_units(3 * a, m), m), 3 * a,
                  0.5 * m.velocity_unit / m.counts_per_rad());
      EXPECT_NEAR(torque_units_to_nm(nm_to_torque_units(40 * a, m), m), 40 * a,
                  0.5 * m.torque_unit());
      EXPECT_NEAR(strain_raw_to_nm(nm_to_strain_raw(40 * a, hw.strain[j]), hw.strain[j]), 40 * a,
                  0.5 * std::abs(hw.strain[j].scale));
    }
  }
}

TEST_F(Units, FootForce) {
  hw.foot_offset_raw = 20;
  hw.foot_scale = 2.0;
  EXPECT_DOUBLE_EQ(foot_raw_to_force(70, hw), 100.0);
  EXPECT_EQ(force_to_foot_raw(100.0, hw), 70);
}

}  // namespace
}  // namespace exodyad::devices
