// The master (devices::X2Device) against one simulated X2's CANopen nodes (sim::X2Nodes) over
// VirtualBus, stepped clock: start-up with SDO configuration, enabling, torque sign and scale,
// conversions, strain-gauge zeroing. Expected numbers from docs/hardware.md by hand.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "canopen/cia402.hpp"
#include "devices/units.hpp"
#include "x2_fixture.hpp"

namespace exodyad::sim::testing {
namespace {

using canopen::Cia402State;
using canopen::NmtState;
namespace cia402 = canopen::cia402;

class X2NodesTest : public OneExo {};

TEST_F(X2NodesTest, StartUpConfiguresEveryNodeAndStopsAtSwitchedOn) {
  build();
  start_up();
  for (int j = 0; j < 4; ++j) {
    canopen::SlaveNode& d = nodes->drive(j);
    EXPECT_EQ(d.nmt_state(), NmtState::Operational);
    EXPECT_EQ(d.cia402()->state(), Cia402State::SwitchedOn) << "drive " << j;
    EXPECT_EQ(d.value<std::int8_t>(cia402::kModesDisplay), 10);  // cyclic synchronous torque
    // 0x1016:1 = master 80 (0x50) with 150 ms: 0x00500096.
    EXPECT_EQ(d.value<std::uint32_t>(0x1016, 1), 0x00500096u);
    EXPECT_EQ(d.value<std::uint16_t>(0x1017, 0), 50);
    EXPECT_EQ(d.value<std::uint16_t>(cia402::kMaxTorque, 0), 2559);  // 100 Nm, rounded down
    // Compact layout: TPDO1 0x180+n statusword + torque, TPDO2 position + velocity, RPDO1.
    EXPECT_EQ(d.value<std::uint32_t>(0x1800, 1), 0x181u + j);
    EXPECT_EQ(d.value<std::uint32_t>(0x1A00, 1), 0x60410010u);
    EXPECT_EQ(d.value<std::uint32_t>(0x1A00, 2), 0x60770010u);
    EXPECT_EQ(d.value<std::uint32_t>(0x1A01, 1), 0x60640020u);
    EXPECT_EQ(d.value<std::uint32_t>(0x1600, 2), 0x60710010u);
  }
  for (NodeId id : {17, 18, 19, 20, 33, 34}) {
    canopen::SlaveNode& n = nodes->node(id);
    EXPECT_EQ(n.nmt_state(), NmtState::Operational);
    EXPECT_EQ(n.value<std::uint8_t>(0x1800, 2), 1) << "node " << int{id};  // every SYNC
    EXPECT_EQ(n.value<std::uint32_t>(0x1A00, 1), 0x64020120u);
    EXPECT_EQ(n.value<std::uint16_t>(0x1017, 0), 50);
  }
  EXPECT_EQ(nodes->node(9).value<std::uint32_t>(0x1800, 1), 0x189u);
  EXPECT_TRUE(nodes->imu().capturing());
  // No torque: nothing was enabled.
  const devices::X2Reading& r = tick();
  EXPECT_EQ(r.missing_mask, 0u);
  EXPECT_FALSE(r.all_operation_enabled);
  for (int j = 0; j < 4; ++j) {
    EXPECT_EQ(r.drive_state[j], Cia402State::SwitchedOn);
    EXPECT_EQ(nodes->applied_torque()[j], 0.0);
  }
}

TEST_F(X2NodesTest, TorqueReachesThePlantOnlyWhenEnabledWithSignAndScale) {
  build();
  start_up();
  dev->set_torque({10.0, 10.0, 0.0, 0.0});
  ticks(3);
  EXPECT_EQ(nodes->drive(1).value<std::int16_t>(cia402::kTargetTorque, 0), 0);
  EXPECT_EQ(nodes->applied_torque()[1], 0.0);
  enable();
  tick();  // the command of this tick is applied at the next SYNC
  tick();
  // +10 Nm: 10 / 0.0390775 = 255.9 -> 256 units; the knee's drive sees -256 (flexion negative).
  EXPECT_EQ(nodes->drive(0).value<std::int16_t>(cia402::kTargetTorque, 0), 256);
  EXPECT_EQ(nodes->drive(1).value<std::int16_t>(cia402::kTargetTorque, 0), -256);
  // The plant receives +10.004 Nm of flexion at both (256 x 0.0390775 Nm).
  EXPECT_NEAR(nodes->applied_torque()[0], 256 * 0.0390775, 1e-12);
  EXPECT_NEAR(nodes->applied_torque()[1], 256 * 0.0390775, 1e-12);
  EXPECT_NEAR(exo->truth().tau_motor[1], 256 * 0.0390775, 1e-12);
  // And the drive's torque actual comes back as flexion too.
  EXPECT_NEAR(dev->reading().tau_motor[1], 256 * 0.0390775, 1e-9);
  // Beyond the drive's 0x6072 limit (2559 units = 99.9993 Nm) the drive clamps.
  dev->set_torque({0.0, 0.0, 0.0, -300.0});
  ticks(2);
  EXPECT_EQ(nodes->drive(3).value<std::int16_t>(cia402::kTargetTorque, 0), 7677);  // 300 / unit
  EXPECT_NEAR(nodes->applied_torque()[3], -2559 * 0.0390775, 1e-9);
  // Disable: back to Switched On and zero torque at once.
  dev->disable(clock.now());
  ticks(3);
  EXPECT_EQ(dev->reading().drive_state[3], Cia402State::SwitchedOn);
  EXPECT_EQ(nodes->applied_torque()[3], 0.0);
}

TEST_F(X2NodesTest, MeasurementsRoundTripWithinQuantization) {
  plant.walking = true;
  build();
  start_up();
  ticks(100);
  for (int k = 0; k < 50; ++k) {
    const devices::X2Reading& r = tick();
    ASSERT_EQ(r.missing_mask, 0u);
    const SimulatedSensors& s = exo->sensors();
    const PlantTruth& t = exo->truth();
    for (int j = 0; j < 4; ++j) {
      const double cpr = hw.drives[j].counts_per_rad();
      EXPECT_NEAR(r.q[j], s.joint_position[j], 1e-9);
      EXPECT_NEAR(r.q[j], t.q[j + 1], 0.5 / cpr + 1e-12);
      EXPECT_NEAR(r.qd[j], s.joint_velocity[j], 1e-9);
      EXPECT_NEAR(r.tau_motor[j], s.motor_torque[j], 1e-9);
      EXPECT_NEAR(r.tau_strain[j], s.strain_torque[j], 1e-9);  // nominal offsets, not yet zeroed
    }
    for (int f = 0; f < 2; ++f) {
      EXPECT_EQ(r.foot_force[f], s.foot_force[f]);
      EXPECT_EQ(r.foot_contact[f], s.foot_force[f] > 100);
    }
    EXPECT_NEAR(r.imu_quaternion_wxyz[0], s.imu_orientation.w(), 1e-7);
    EXPECT_NEAR(r.imu_quaternion_wxyz[2], s.imu_orientation.y(), 1e-7);
    EXPECT_NEAR(r.imu_gyro[1], s.imu_gyro.y(), 1e-6);
  }
  EXPECT_TRUE(dev->reading().dead_man_held);  // green held by default
  EXPECT_FALSE(dev->reading().estop_pressed);
  exo->release_dead_man();
  exo->press_estop();
  tick();
  EXPECT_FALSE(dev->reading().dead_man_held);
  EXPECT_TRUE(dev->reading().estop_pressed);
  EXPECT_TRUE(dev->reading().buttons[0]);
}

TEST_F(X2NodesTest, StrainZeroingRemovesTheSimulatedOffset) {
  plant.sensors.strain_offset_spread = 8.0;  // Nm: make the offsets plainly visible
  // Unloaded: no friction and no motor noise, so a still, unpowered exo transmits no torque and
  // the gauges read their offset error plus noise only.
  plant.friction.viscous.setZero();
  plant.friction.coulomb.setZero();
  user.motor_noise = 0;
  build();
  start_up();
  ticks(100);  // the standing user settles
  const Vec4 offset = exo->sensor_model().strain_offset();
  ASSERT_GT(offset.cwiseAbs().maxCoeff(), 2.0);
  dev->start_strain_zeroing(300);
  for (int k = 0; k < 300; ++k) {
    ASSERT_EQ(dev->zeroing_state(), devices::ZeroingState::Running);
    tick();
  }
  ASSERT_EQ(dev->zeroing_state(), devices::ZeroingState::Done);
  EXPECT_EQ(dev->zeroing_constant_mask(), 0);  // noisy gauges, none stuck
  for (int j = 0; j < 4; ++j) {
    // The zeroed offset, seen as torque, is the gauge's offset error (noise 0.5 Nm / sqrt(300)
    // = 0.03 Nm, quantization up to 0.16 Nm).
    const double found = (dev->strain_offsets()[j] - 1500.0) * hw.strain[j].scale;
    EXPECT_NEAR(found, offset[j], 0.25) << "joint " << j;
  }
  Vec4 mean = Vec4::Zero(), truth = Vec4::Zero();
  for (int k = 0; k < 200; ++k) {
    const devices::X2Reading& r = tick();
    for (int j = 0; j < 4; ++j) {
      mean[j] += r.tau_strain[j] / 200;
      truth[j] += exo->truth().tau_strain[j] / 200;
    }
  }
  for (int j = 0; j < 4; ++j) EXPECT_NEAR(mean[j], truth[j], 0.25) << "joint " << j;
}

TEST_F(X2NodesTest, ZeroingFlagsAStuckGauge) {
  build();
  start_up();
  tick();
  exo->stick_strain_gauge(2);
  dev->start_strain_zeroing(50);
  ticks(50);
  ASSERT_EQ(dev->zeroing_state(), devices::ZeroingState::Done);
  EXPECT_EQ(dev->zeroing_constant_mask(), 1 << 2);
}

TEST_F(X2NodesTest, BadZeroingRequestIsRefused) {
  build();
  EXPECT_THROW(dev->start_strain_zeroing(0), std::invalid_argument);
}

}  // namespace
}  // namespace exodyad::sim::testing
