// Faults the devices layer must surface to the supervisor, injected at the CAN level in the
// simulated nodes: frame loss (random and burst), heartbeat loss, EMCY, bus-off, the drives' own
// heartbeat consumer on the master, and nodes that do not answer at start-up.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "canopen/cia402.hpp"
#include "canopen/emcy.hpp"
#include "x2_fixture.hpp"

namespace exodyad::sim::testing {
namespace {

using canopen::Cia402State;
using devices::NodeRole;
using ::testing::HasSubstr;

class X2Faults : public OneExo {};

TEST_F(X2Faults, RandomLossIsCountedAndTolerated) {
  build();
  start_up();
  events();
  nodes->set_random_frame_loss(0.01);
  std::uint32_t worst = 0;
  for (int k = 0; k < 1000; ++k) worst = std::max(worst, tick().max_consecutive_missing);
  const devices::X2Reading& r = dev->reading();
  // Expected slot-cycles missed: 1000 x (15 one-frame slots x 0.01 + the IMU's 4 frames
  // 1 - 0.99^4 = 0.039) = 189; the binomial spread is about 14.
  EXPECT_GT(r.missing_total, 120u);
  EXPECT_LT(r.missing_total, 260u);
  EXPECT_GT(nodes->frames_dropped(), 0u);
  EXPECT_LE(worst, hw.max_missing_cycles);
  EXPECT_TRUE(of_kind(events(), X2EventKind::PdoMissingFault).empty());
}

TEST_F(X2Faults, BurstLossOfOneNodeExceedsTheBound) {
  build();
  start_up();
  events();
  nodes->lose_frames(6, 18);  // the left knee's strain gauge, six cycles
  const int slot = devices::kSlotStrain + 1;
  for (std::uint32_t k = 1; k <= 6; ++k) {
    const devices::X2Reading& r = tick();
    EXPECT_EQ(r.missing_mask, 1u << slot) << "cycle " << k;
    EXPECT_EQ(r.consecutive_missing[slot], k);
    EXPECT_FALSE(r.fresh(slot));
    const auto faults = of_kind(events(), X2EventKind::PdoMissingFault);
    // max_missing_cycles = 3: the 4th consecutive miss is the fault, reported once.
    EXPECT_EQ(r.missing_fault, k >= 4);
    ASSERT_EQ(faults.size(), k == 4 ? 1u : 0u) << "cycle " << k;
    if (k == 4) {
      EXPECT_EQ(faults[0].value, static_cast<std::uint32_t>(slot));
      EXPECT_EQ(faults[0].role, NodeRole::StrainGauge);
      EXPECT_EQ(faults[0].index, 1);
      EXPECT_EQ(faults[0].node, 18);
    }
  }
  const devices::X2Reading& r = tick();
  EXPECT_EQ(r.missing_mask, 0u);
  EXPECT_FALSE(r.missing_fault);
  EXPECT_EQ(of_kind(events(), X2EventKind::PdoRecovered).size(), 1u);
}

TEST_F(X2Faults, HeartbeatLossOfANodeIsAnEvent) {
  build();
  start_up();
  ticks(20);
  events();
  nodes->suppress_heartbeat(33, true);
  // Beats every 50 ms, the master gives up after 150 ms of silence: within 50 + 150 ms + a tick.
  int lost_at = -1;
  for (int k = 1; k <= 80 && lost_at < 0; ++k) {
    tick();
    for (const X2Event& e : events())
      if (e.kind == X2EventKind::HeartbeatLost) {
        EXPECT_EQ(e.node, 33);
        EXPECT_EQ(e.role, NodeRole::Foot);
        EXPECT_EQ(e.index, 0);
        lost_at = k;
      }
  }
  ASSERT_GT(lost_at, 0) << "no HeartbeatLost";
  EXPECT_GE(lost_at * 3, 150 - 50);
  EXPECT_LE(lost_at * 3, 200 + 3);
  // Its PDOs still come: only the heartbeat is gone.
  EXPECT_EQ(dev->reading().missing_mask, 0u);
  nodes->suppress_heartbeat(33, false);
  ticks(20);
  EXPECT_EQ(of_kind(events(), X2EventKind::HeartbeatResumed).size(), 1u);
}

TEST_F(X2Faults, DriveEmcyIsReportedWithItsCodeAndTheDriveFaults) {
  build();
  start_up();
  enable();
  dev->set_torque({5, 5, 5, 5});
  ticks(2);
  events();
  nodes->raise_drive_fault(2, 0x2310);  // right hip, "current, device output side"
  ticks(4);
  const auto all = events();
  const auto emcy = of_kind(all, X2EventKind::Emergency);
  ASSERT_EQ(emcy.size(), 1u);
  EXPECT_EQ(emcy[0].node, 3);
  EXPECT_EQ(emcy[0].role, NodeRole::Drive);
  EXPECT_EQ(emcy[0].index, 2);
  EXPECT_EQ(emcy[0].code, 0x2310);
  EXPECT_THAT(canopen::emcy_code_text(emcy[0].code), HasSubstr("urrent"));
  EXPECT_EQ(of_kind(all, X2EventKind::DriveFault).size(), 1u);
  EXPECT_EQ(dev->reading().drive_state[2], Cia402State::Fault);
  EXPECT_TRUE(dev->reading().any_drive_fault);
  EXPECT_EQ(nodes->applied_torque()[2], 0.0);
  EXPECT_NE(nodes->applied_torque()[0], 0.0);  // the others are untouched by the device layer
  // Enabling again is refused until an explicit fault reset.
  EXPECT_EQ(dev->request(2, canopen::Cia402Goal::OperationEnabled, clock.now()),
            canopen::Cia402Request::RefusedFault);
  dev->request(2, canopen::Cia402Goal::FaultReset, clock.now());
  ticks(4);
  EXPECT_EQ(dev->reading().drive_state[2], Cia402State::SwitchOnDisabled);
  EXPECT_EQ(of_kind(events(), X2EventKind::EmergencyReset).size(), 1u);
}

TEST_F(X2Faults, EmcyOfASensorNode) {
  build();
  start_up();
  events();
  nodes->raise_emcy(19, 0x5000, canopen::error_register::kManufacturer);
  tick();
  const auto emcy = of_kind(events(), X2EventKind::Emergency);
  ASSERT_EQ(emcy.size(), 1u);
  EXPECT_EQ(emcy[0].role, NodeRole::StrainGauge);
  EXPECT_EQ(emcy[0].index, 2);
  EXPECT_EQ(emcy[0].code, 0x5000);
}

TEST_F(X2Faults, AnUnknownStatuswordIsReported) {
  build();
  start_up();
  events();
  // 0x0009: "ready to switch on" and "fault" together, no CiA 402 state (masks 0x4F/0x6F).
  nodes->drive(3).set_value<std::uint16_t>(canopen::cia402::kStatusword, 0, 0x0009);
  const devices::X2Reading& r = tick();
  EXPECT_EQ(r.drive_state[3], Cia402State::Unknown);
  const auto unknown = of_kind(events(), X2EventKind::DriveUnknownStatusword);
  ASSERT_EQ(unknown.size(), 1u);
  EXPECT_EQ(unknown[0].node, 4);
  EXPECT_EQ(unknown[0].value, 0x0009u);
  // Enabling is refused while the drive's state is unknown.
  EXPECT_EQ(dev->request(3, canopen::Cia402Goal::OperationEnabled, clock.now()),
            canopen::Cia402Request::RefusedUnknownState);
}

TEST_F(X2Faults, BusOffOfTheMasterIsReported) {
  build();
  start_up();
  events();
  master_main->inject_state(can::BusState::BusOff);
  const devices::X2Reading& r = tick();
  const auto bus = of_kind(events(), X2EventKind::BusStateChanged);
  ASSERT_EQ(bus.size(), 1u);
  EXPECT_EQ(bus[0].bus_state, can::BusState::BusOff);
  EXPECT_EQ(bus[0].channel, 0);
  EXPECT_EQ(r.bus_state, can::BusState::BusOff);
  EXPECT_GT(r.send_failures, 0u);  // SYNC and RPDOs refused
  EXPECT_EQ(r.missing_mask & ~(1u << devices::kSlotImu),
            r.expected_mask & ~(1u << devices::kSlotImu));
  master_main->inject_state(can::BusState::ErrorActive);
  tick();
  EXPECT_EQ(of_kind(events(), X2EventKind::BusStateChanged).size(), 1u);
}

TEST_F(X2Faults, BusOffOfTheNodesEndsInMissingPdosAndLostHeartbeats) {
  build();
  start_up();
  events();
  nodes_main->inject_state(can::BusState::BusOff);
  ticks(4);
  const auto faults = of_kind(events(), X2EventKind::PdoMissingFault);
  EXPECT_EQ(faults.size(), 15u);  // every main-bus slot; the IMU has its own channel
  ticks(60);
  EXPECT_EQ(of_kind(events(), X2EventKind::HeartbeatLost).size(), 11u);
}

TEST_F(X2Faults, DrivesStopByThemselvesWhenTheMasterDies) {
  build();
  start_up();
  enable();
  dev->set_torque({10, -10, 10, -10});
  ticks(5);
  ASSERT_NE(nodes->applied_torque()[1], 0.0);
  // The engine is killed: no SYNC, no heartbeat, no RPDO. The drives' timers still run.
  const canopen::Time last_beat = clock.now();  // the master beat at most 50 ms before this
  canopen::Time tripped{};
  for (int k = 0; k < 100 && tripped == canopen::Time{}; ++k) {
    clock.advance(3ms);
    nodes->tick(clock.now());
    if (nodes->drive(0).cia402()->state() == Cia402State::Fault) tripped = clock.now();
  }
  ASSERT_NE(tripped, canopen::Time{}) << "the drives never reacted";
  // 0x1016: 150 ms after the master's last beat (which was at most 50 ms before it died), plus
  // the 6 ms fault reaction.
  EXPECT_LE(tripped - last_beat, 150ms + 6ms + 3ms);
  EXPECT_GE(tripped - last_beat, 150ms - 50ms);
  for (int j = 0; j < 4; ++j) {
    EXPECT_EQ(nodes->drive(j).cia402()->state(), Cia402State::Fault) << "drive " << j;
    EXPECT_NE(
        nodes->drive(j).value<std::uint8_t>(0x1001, 0) & canopen::error_register::kCommunication,
        0);
  }
  // Whatever comes next, the plant gets no torque from these drives.
  auto raw = main.open();
  raw->send(can::Frame::make(canopen::cob::kSync, {}));
  EXPECT_EQ(nodes->applied_torque(), Vec4::Zero());
}

TEST_F(X2Faults, ANodeThatDoesNotBootIsNamed) {
  hw.startup.boot_timeout_ms = 20;  // wall clock: keep the test fast
  build();
  nodes->silence_node(18, true);
  nodes->silence_node(34, true);
  const devices::StartupResult r = dev->start_up(clock);
  ASSERT_FALSE(r.ok);
  EXPECT_THAT(r.message,
              HasSubstr("X2 'A': no boot-up within 20 ms after NMT reset communication"));
  EXPECT_THAT(r.message,
              HasSubstr("node 18 (strain gauge, left knee), node 34 (foot sensor, right foot)"));
  EXPECT_EQ(r.failed_nodes, (std::vector<NodeId>{18, 34}));
}

TEST_F(X2Faults, ASilentImuIsNamed) {
  hw.imu.reply_timeout_ms = 20;
  build();
  nodes->set_imu_silent(true);
  const devices::StartupResult r = dev->start_up(clock);
  ASSERT_FALSE(r.ok);
  EXPECT_THAT(r.message, HasSubstr("IMU (network id 1, replies on 0x011) did not answer a poll"));
}

TEST_F(X2Faults, ADriveThatCannotSwitchOnIsNamed) {
  build();
  nodes->raise_drive_fault(1, 0x3210, /*persistent=*/true);  // over-voltage, stays
  const devices::StartupResult r = dev->start_up(clock);
  ASSERT_FALSE(r.ok);
  EXPECT_THAT(r.message,
              HasSubstr("node 2 (drive, left knee) in fault after a fault reset (statusword 0x"));
  EXPECT_EQ(r.failed_nodes, (std::vector<NodeId>{2}));
}

// A drive found in Fault at start-up whose cause is gone (the usual one: the last command's
// heartbeat stopped and the drive reacted as its 0x6007 says): start-up resets it and switches
// it on, and that fault is not reported to the session as one of its own.
TEST_F(X2Faults, ADriveFoundInAFaultThatResetsIsSwitchedOn) {
  build();
  nodes->raise_drive_fault(1, 0x8130, /*persistent=*/false);  // heartbeat error, gone
  const devices::StartupResult r = dev->start_up(clock);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(nodes->drive_state(1), canopen::Cia402State::SwitchedOn);
  devices::X2Event e;
  while (dev->pop_event(e)) EXPECT_NE(e.kind, devices::X2EventKind::DriveFault) << e.node;
}

TEST_F(X2Faults, MissedPdosBeforeTheBoundAreFlaggedNotUsed) {
  build();
  start_up();
  ticks(2);
  const double q_before = dev->reading().q[0];
  nodes->lose_frames(1, 1);  // the left hip drive, one cycle
  exo->set_backpack_torque(0);
  const devices::X2Reading& r = tick();
  EXPECT_FALSE(r.fresh(devices::kSlotDrivePosition + 0));
  EXPECT_FALSE(r.fresh(devices::kSlotDriveStatus + 0));
  EXPECT_EQ(r.q[0], q_before);  // kept, and flagged stale
  EXPECT_FALSE(r.missing_fault);
}

}  // namespace
}  // namespace exodyad::sim::testing
