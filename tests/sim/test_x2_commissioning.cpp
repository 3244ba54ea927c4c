// Commissioning against the simulated X2 in its factory state: what the nodes are before the
// master writes anything, the drive set-up of the description (profile torque or CST, factory or
// compact PDO layout) written and read back, and the start-ups refused before anything is
// written: a drive without the mode asked for, another rated torque, a mapping that is not the
// factory one, a 0x6007 that stays 0; and a drive that changes a value it accepted.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "canopen/cia402.hpp"
#include "devices/bus_frames.hpp"
#include "x2_fixture.hpp"

namespace exodyad::sim::testing {
namespace {

using canopen::Cia402State;
using ::testing::HasSubstr;
namespace cia402 = canopen::cia402;

class Commissioning : public OneExo {
 protected:
  void build_with(const X2Firmware& fw) { build(fw); }
  std::string refused() {
    const devices::StartupResult r = dev->start_up(clock);
    EXPECT_FALSE(r.ok);
    return r.message;
  }
  // Nothing was written to any drive: their heartbeat producers are the factory's 0.
  void expect_untouched() {
    for (int j = 0; j < 4; ++j) {
      EXPECT_EQ(nodes->drive(j).value<std::uint16_t>(0x1017, 0), 0) << "drive " << j;
      EXPECT_EQ(nodes->drive(j).value<std::uint32_t>(0x1016, 1), 0u) << "drive " << j;
    }
  }
};

TEST_F(Commissioning, FactoryStateIsNotTheMastersConfiguration) {
  build();
  for (int j = 0; j < 4; ++j) {
    canopen::SlaveNode& d = nodes->drive(j);
    const unsigned n = hw.drive_nodes[j];
    EXPECT_EQ(d.value<std::uint16_t>(0x1017, 0), 0);   // no heartbeat
    EXPECT_EQ(d.value<std::uint32_t>(0x1016, 1), 0u);  // nobody supervised
    EXPECT_EQ(d.value<std::int16_t>(cia402::kAbortConnectionOption), 1);
    EXPECT_EQ(d.value<std::uint32_t>(cia402::kMotorRatedTorque), 319u);
    // CORC's layout: TPDO1 statusword, TPDO2 position + velocity, TPDO3 torque, RPDO1
    // controlword, RPDO4 target torque.
    EXPECT_EQ(d.value<std::uint32_t>(0x1800, 1), 0x180 + n);
    EXPECT_EQ(d.value<std::uint8_t>(0x1A00, 0), 1);
    EXPECT_EQ(d.value<std::uint32_t>(0x1A00, 1), 0x60410010u);
    EXPECT_EQ(d.value<std::uint32_t>(0x1A02, 1), 0x60770010u);
    EXPECT_EQ(d.value<std::uint32_t>(0x1803, 1), 0x80000480u + n);  // TPDO4 not valid
    EXPECT_EQ(d.value<std::uint32_t>(0x1403, 1), 0x500 + n);
    EXPECT_EQ(d.value<std::uint8_t>(0x1403, 2), 0xFF);
  }
  // Sensor nodes send on their own (event-driven), as CORC receives them unconfigured.
  for (NodeId id : {17, 33, 9}) {
    EXPECT_EQ(nodes->node(id).value<std::uint8_t>(0x1800, 2), 0xFF) << int{id};
    EXPECT_EQ(nodes->node(id).value<std::uint16_t>(0x1017, 0), 0) << int{id};
  }
}

TEST_F(Commissioning, ProfileTorqueKeepsTheFactoryLayoutAndDrivesThePlant) {
  hw.drive_setup.drive_mode = devices::DriveMode::ProfileTorque;
  hw.drive_setup.pdo_layout = devices::PdoLayout::Factory;
  hw.drive_setup.error_behaviour = 1;
  build();
  start_up();
  for (int j = 0; j < 4; ++j) {
    canopen::SlaveNode& d = nodes->drive(j);
    EXPECT_EQ(d.value<std::int8_t>(cia402::kModesDisplay), 4);
    EXPECT_EQ(d.value<std::uint32_t>(0x1A00, 1), 0x60410010u);  // kept
    EXPECT_EQ(d.value<std::uint8_t>(0x1A02, 0), 1);
    EXPECT_EQ(d.value<std::uint32_t>(0x1016, 1), 0x00500096u);
    EXPECT_EQ(d.value<std::uint8_t>(0x1029, 1), 1);
  }
  const devices::X2Reading& r = tick();
  EXPECT_EQ(r.missing_mask, 0u);
  enable();
  dev->set_torque({10.0, 10.0, 0.0, 0.0});
  ticks(2);
  EXPECT_EQ(nodes->drive(1).value<std::int16_t>(cia402::kTargetTorque, 0), -256);
  EXPECT_NEAR(nodes->applied_torque()[1], 256 * 0.0390775, 1e-12);
  EXPECT_NEAR(dev->reading().tau_motor[1], 256 * 0.0390775, 1e-9);  // TPDO3, decoded
}

TEST_F(Commissioning, CstWritesTheInterpolationPeriod) {
  build();
  start_up();
  canopen::SlaveNode& d = nodes->drive(2);
  EXPECT_EQ(d.value<std::int8_t>(cia402::kModesDisplay), 10);
  EXPECT_EQ(d.value<std::uint8_t>(cia402::kInterpolationPeriod, 1), 30);  // 30 x 10^-4 s
  EXPECT_EQ(d.value<std::int8_t>(cia402::kInterpolationPeriod, 2), -4);
  EXPECT_EQ(d.value<std::uint32_t>(0x1006, 0), 3000u);        // us
  EXPECT_EQ(d.value<std::uint32_t>(0x1403, 1), 0x80000503u);  // compact: RPDO4 invalidated
}

TEST_F(Commissioning, CstOnADriveWithoutMode10IsRefusedBeforeAnythingIsWritten) {
  X2Firmware fw;
  fw.supported_modes = 0x000001ED;  // pp, pv, tq, hm, ip, csp, csv
  build_with(fw);
  const std::string m = refused();
  EXPECT_THAT(m, HasSubstr("X2 'A': node 1 (drive, left hip): 0x6502 supported drive modes "
                           "0x000001ED has no cyclic synchronous torque (10)"));
  EXPECT_THAT(m, HasSubstr("drive_setup.drive_mode = \"cst\""));
  EXPECT_THAT(m, HasSubstr("profile torque (4)"));
  expect_untouched();
  EXPECT_EQ(nodes->drive(0).cia402()->state(), Cia402State::SwitchOnDisabled);
}

TEST_F(Commissioning, AnotherRatedTorqueIsRefused) {
  X2Firmware fw;
  fw.motor_rated_torque_mnm = 300;
  build_with(fw);
  EXPECT_THAT(refused(), HasSubstr("node 1 (drive, left hip): 0x6076 motor rated torque reads 300 "
                                   "mNm, the description's drives.left_hip.motor_rated_torque"));
  expect_untouched();
}

TEST_F(Commissioning, AMappingThatIsNotTheFactoryOneIsRefused) {
  hw.drive_setup.pdo_layout = devices::PdoLayout::Factory;
  build();
  canopen::PdoConfig other;
  other.cob_id = 0x383;
  other.transmission_type = 1;
  other.mapping.add<std::int16_t>(cia402::kTorqueActual).add<std::uint16_t>(cia402::kStatusword);
  nodes->drive(2).pdos().set_default(canopen::SlavePdos::Direction::Transmit, 3, other);
  EXPECT_THAT(refused(),
              HasSubstr("node 3 (drive, right hip): TPDO3 (0x1802/0x1A02) maps 0x6077:00 (16 "
                        "bits), 0x6041:00 (16 bits), expected 0x6077:00 (16 bits)"));
  expect_untouched();
}

TEST_F(Commissioning, AKeptZeroAbortOptionIsRefusedAndAFixedOneCannotBeWritten) {
  X2Firmware fw;
  fw.abort_connection_option = 0;
  fw.abort_connection_writable = false;
  hw.drive_setup.abort_connection_option = -1;  // keep the drive's
  build_with(fw);
  EXPECT_THAT(refused(), HasSubstr("node 1 (drive, left hip): 0x6007 abort connection option code "
                                   "is 0 (no action)"));
  expect_untouched();
  hw.drive_setup.abort_connection_option = 1;
  build_with(fw);
  EXPECT_THAT(refused(), HasSubstr("node 1 (drive, left hip): writing 1 to 0x6007:00 abort "
                                   "connection option code: node 1 object 0x6007:00: SDO aborted "
                                   "by the server 0x06010002"));
}

// A drive that accepts a value and keeps another (here: clamps its torque limit).
class Clamp final : public canopen::ObjectObserver {
  void after_write(const canopen::ObjectEntry& e) override {
    auto& entry = const_cast<canopen::ObjectEntry&>(e);
    if (entry.get<std::uint16_t>() > 2000) entry.set<std::uint16_t>(2000);
  }
};

TEST_F(Commissioning, AValueTheDriveChangedStopsTheStartUp) {
  build();
  Clamp clamp;
  nodes->drive(3).od().set_observer(cia402::kMaxTorque, 0, &clamp);
  EXPECT_THAT(refused(), HasSubstr("X2 'A': node 4 (drive, right knee): 0x6072:00 max torque: "
                                   "wrote 2559, read back 2000"));
}

// Worst-case bits (can/bitload.hpp): 55 empty, 75 with 2 bytes, 95 with 4, 135 with 8.
TEST(CommissioningBusLoad, TheFactoryLayoutsFiveFramesPerDrive) {
  devices::X2Config c;
  c.drive_setup.pdo_layout = devices::PdoLayout::Factory;
  std::uint32_t bits = 0;
  for (const auto& f : devices::bus_frames(c, devices::Channel::Main))
    bits += f.per_cycle * can::frame_bits(f.data_bytes);
  // SYNC + 4 x (2 + 8 + 2 + 2 + 2 bytes) + 4 strain + 2 feet + handle.
  EXPECT_EQ(bits, 55u + 4 * (75 + 135 + 75 + 75 + 75) + 4 * 135 + 2 * 135 + 95);  // 2700
  const double factory = devices::bus_load(c, 1000.0 / 3.0).main_percent;
  c.drive_setup.pdo_layout = devices::PdoLayout::Compact;
  const double compact = devices::bus_load(c, 1000.0 / 3.0).main_percent;
  EXPECT_NEAR(factory - compact, 100.0 * 4 * (435 - 325) / 3e-3 / 1e6, 1e-9);
  std::printf(
      "[ measured ] main channel at 333 Hz, 1 Mbit/s, worst-case stuffing, heartbeats "
      "included: factory layout %.1f %%, compact %.1f %%\n",
      factory, compact);
}

}  // namespace
}  // namespace exodyad::sim::testing
