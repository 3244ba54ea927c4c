// NMT and heartbeat: golden frames (CiA 301 7.2.8.3), the slave's NMT state
// machine, boot-up detection, heartbeat loss on both sides with a stepped clock.
#include <gtest/gtest.h>

#include "canopen/heartbeat.hpp"
#include "canopen/nmt.hpp"
#include "canopen/pdo_config.hpp"
#include "fixture.hpp"

namespace exodyad::canopen::testing {
namespace {

constexpr NodeId kNode = 5;

SlaveConfig node_config(NodeId id = kNode) {
  SlaveConfig c;
  c.node_id = id;
  return c;
}

class Nmt : public Lockstep {
 protected:
  Nmt() : slave(bus, node_config()) {
    make_master();
    add(slave);
  }
  AttachedSlave slave;
};

TEST_F(Nmt, CommandGoldenFrames) {
  NmtMaster& nmt = master->nmt();
  nmt.start(kNode);
  nmt.stop(kNode);
  nmt.enter_preoperational(kNode);
  nmt.reset_node(kNode);
  nmt.reset_communication(kNode);
  nmt.start(0);  // all nodes
  const auto f = spy.take(0x000);
  ASSERT_EQ(f.size(), 6u);
  EXPECT_EQ(f[0], frame(0x000, {0x01, 0x05}));
  EXPECT_EQ(f[1], frame(0x000, {0x02, 0x05}));
  EXPECT_EQ(f[2], frame(0x000, {0x80, 0x05}));
  EXPECT_EQ(f[3], frame(0x000, {0x81, 0x05}));
  EXPECT_EQ(f[4], frame(0x000, {0x82, 0x05}));
  EXPECT_EQ(f[5], frame(0x000, {0x01, 0x00}));
  EXPECT_THROW(nmt_frame(NmtCommand::Start, 128), std::invalid_argument);
}

TEST_F(Nmt, BootUpGoldenFrameAndDetection) {
  slave->boot(now);
  EXPECT_EQ(spy.take(), std::vector<can::Frame>{frame(0x705, {0x00})});
  EXPECT_EQ(slave->nmt_state(), NmtState::PreOperational);
  master->process(now);
  EXPECT_EQ(master->boot_count(kNode), 1u);
  Event e;
  ASSERT_TRUE(master->events().pop(e));
  EXPECT_EQ(e.kind, EventKind::BootUp);
  EXPECT_EQ(e.node, kNode);
}

TEST_F(Nmt, SlaveStateMachineFollowsCommandsAndResetsBootAgain) {
  slave->boot(now);
  NmtMaster& nmt = master->nmt();
  nmt.start(kNode);
  EXPECT_EQ(slave->nmt_state(), NmtState::Operational);
  nmt.stop(kNode);
  EXPECT_EQ(slave->nmt_state(), NmtState::Stopped);
  nmt.enter_preoperational(kNode);
  EXPECT_EQ(slave->nmt_state(), NmtState::PreOperational);
  nmt.start(7);  // another node: ignored
  EXPECT_EQ(slave->nmt_state(), NmtState::PreOperational);
  nmt.start(0);  // broadcast
  EXPECT_EQ(slave->nmt_state(), NmtState::Operational);
  // Reset communication: communication objects back to defaults, boot-up again.
  slave->set_value<std::uint16_t>(0x1017, 0, 77);
  spy.take();
  nmt.reset_communication(kNode);
  EXPECT_EQ(spy.take(0x705), std::vector<can::Frame>{frame(0x705, {0x00})});
  EXPECT_EQ(slave->nmt_state(), NmtState::PreOperational);
  EXPECT_EQ(slave->value<std::uint16_t>(0x1017), 0);
  master->process(now);
  EXPECT_EQ(master->boot_count(kNode), 2u);  // power-on and the reset
  nmt.reset_node(kNode);
  master->process(now);
  EXPECT_EQ(master->boot_count(kNode), 3u);
}

TEST_F(Nmt, StoppedNodeAnswersNoSdo) {
  slave->boot(now);
  master->nmt().stop(kNode);
  master->sdo().set_timeout(20ms);
  std::uint32_t v;
  EXPECT_EQ(master->sdo().read(kNode, 0x1000, 0, v).status, SdoResult::Status::Timeout);
  master->nmt().enter_preoperational(kNode);
  EXPECT_TRUE(master->sdo().read(kNode, 0x1000, 0, v).ok());
}

TEST_F(Nmt, WaitForBootUpSeesTheResetNode) {
  slave->boot(now);
  master->process(now);
  const std::uint32_t before = master->boot_count(kNode);
  master->nmt().reset_node(kNode);  // lockstep: boot-up already queued
  EXPECT_TRUE(master->wait_for_boot_up(kNode, 100ms, before));
}

TEST(NmtDecode, RejectsMalformedFrames) {
  NmtCommand c;
  NodeId n;
  EXPECT_TRUE(decode_nmt(frame(0x000, {0x81, 0x00}), c, n));
  EXPECT_EQ(c, NmtCommand::ResetNode);
  EXPECT_FALSE(decode_nmt(frame(0x000, {0x03, 0x05}), c, n));  // unknown command
  EXPECT_FALSE(decode_nmt(frame(0x000, {0x01}), c, n));        // too short
  EXPECT_FALSE(decode_nmt(frame(0x000, {0x01, 0x80}), c, n));  // node 128
  EXPECT_FALSE(decode_nmt(frame(0x001, {0x01, 0x05}), c, n));  // not NMT
}

TEST_F(Nmt, HeartbeatGoldenFramesFromSlaveAndMaster) {
  slave->boot(now);
  ASSERT_TRUE(master->sdo().write<std::uint16_t>(kNode, 0x1017, 0, 50).ok());
  spy.take();
  step(50ms);  // slave's first beat (50 ms after the write), master's first (at once)
  master->nmt().start(kNode);
  step(50ms);  // slave beats again; the master's next is due at 150 ms
  const auto f = spy.take();
  const std::vector<can::Frame> expected = {
      frame(0x705, {0x7F}),        // pre-operational
      frame(0x750, {0x05}),        // master (node 80) operational
      frame(0x000, {0x01, 0x05}),  // start
      frame(0x705, {0x05}),        // operational
  };
  EXPECT_EQ(f, expected);
}

TEST_F(Nmt, MasterDetectsHeartbeatLossWithinTheConsumerTime) {
  slave->boot(now);
  ASSERT_TRUE(master->sdo().write<std::uint16_t>(kNode, 0x1017, 0, 50).ok());
  master->watch_heartbeat(kNode, 150ms, now);
  for (int i = 0; i < 30; ++i) step(10ms);  // 300 ms of beats
  EXPECT_FALSE(master->heartbeats().lost(kNode));
  EXPECT_EQ(kinds(master->events()), std::vector<EventKind>{EventKind::BootUp});
  slave->suppress_heartbeat(true);
  const Time last_beat = now;  // beats at 50 ms multiples: the last at 300 ms
  Time detected{};
  for (int i = 0; i < 30 && detected == Time{}; ++i) {
    step(10ms);
    Event e;
    while (master->events().pop(e))
      if (e.kind == EventKind::HeartbeatLost && e.node == kNode) detected = e.time;
  }
  ASSERT_NE(detected, Time{});
  // Lost once more than 150 ms passed since the last beat, at the first step after.
  EXPECT_GT(detected - last_beat, 150ms);
  EXPECT_LE(detected - last_beat, 160ms);
  EXPECT_TRUE(master->heartbeats().lost(kNode));
  slave->suppress_heartbeat(false);
  for (int i = 0; i < 5; ++i) step(10ms);
  EXPECT_FALSE(master->heartbeats().lost(kNode));
  EXPECT_EQ(kinds(master->events()), std::vector<EventKind>{EventKind::HeartbeatResumed});
}

TEST_F(Nmt, MasterReportsANodeThatNeverSpeaks) {
  master->watch_heartbeat(9, 100ms, now);
  for (int i = 0; i < 10; ++i) step(10ms);
  EXPECT_FALSE(master->heartbeats().lost(9));
  step(10ms);
  EXPECT_TRUE(master->heartbeats().lost(9));
}

TEST(HeartbeatDecode, AcceptsOnlyStatesOfTheStandard) {
  NodeId n;
  NmtState s;
  EXPECT_TRUE(decode_heartbeat(frame(0x77F, {0x04}), n, s));
  EXPECT_EQ(n, 127);
  EXPECT_EQ(s, NmtState::Stopped);
  EXPECT_FALSE(decode_heartbeat(frame(0x700, {0x05}), n, s));  // node 0
  EXPECT_FALSE(decode_heartbeat(frame(0x705, {0x06}), n, s));  // no such state
  EXPECT_FALSE(decode_heartbeat(frame(0x705, {}), n, s));      // empty
  EXPECT_EQ(heartbeat_consumer_entry(80, 250), 0x005000FAu);   // node bits 23..16, ms 15..0
}

// The drive side of heartbeat supervision: the node supervises the master (0x1016) and
// goes through its fault reaction when the master's heartbeat stops.
class DriveSupervisesMaster : public Lockstep {
 protected:
  DriveSupervisesMaster() : drive(bus, config()) {
    make_master();  // node 80, heartbeat every 100 ms
    add(drive);
    drive->boot(now);
  }
  static SlaveConfig config() {
    SlaveConfig c;
    c.node_id = 1;
    c.cia402 = true;
    return c;
  }
  AttachedSlave drive;
};

TEST_F(DriveSupervisesMaster, FaultAndEmcyWhenTheMasterHeartbeatStops) {
  ASSERT_TRUE(set_heartbeat_consumer(master->sdo(), 1, 1, 80, 250).ok());
  EXPECT_EQ(drive->value<std::uint32_t>(0x1016, 1), 0x005000FAu);
  master->nmt().start(1);
  ASSERT_EQ(drive->cia402()->state(), Cia402State::SwitchOnDisabled);
  Time last_beat{};
  for (int i = 0; i < 100; ++i) {  // one second of a live master
    step(10ms);
    if (!spy.take(0x750).empty()) last_beat = now;
  }
  ASSERT_GT(last_beat, Time{} + 800ms);
  EXPECT_FALSE(drive->heartbeat_lost());
  EXPECT_EQ(drive->cia402()->state(), Cia402State::SwitchOnDisabled);
  // The master dies: no more heartbeats; the slave keeps its own time.
  Time tripped{};
  for (int i = 0; i < 40 && tripped == Time{}; ++i) {
    step(10ms, /*master_alive=*/false);
    if (drive->heartbeat_lost()) tripped = now;
  }
  ASSERT_NE(tripped, Time{});
  EXPECT_GT(tripped - last_beat, 250ms);
  EXPECT_LE(tripped - last_beat, 260ms);
  // EMCY 0x8130 with the error register's generic and communication bits.
  const auto emcy = spy.take(0x081);
  ASSERT_EQ(emcy.size(), 1u);
  EXPECT_EQ(emcy[0], frame(0x081, {0x30, 0x81, 0x11, 0, 0, 0, 0, 0}));
  EXPECT_EQ(drive->cia402()->state(), Cia402State::FaultReactionActive);
  step(10ms, false);
  EXPECT_EQ(drive->cia402()->state(), Cia402State::Fault);
  // 0x1029 default: operational -> pre-operational (CiA 301).
  EXPECT_EQ(drive->nmt_state(), NmtState::PreOperational);
  EXPECT_EQ(drive->value<std::uint8_t>(0x1003, 0), 1);
  EXPECT_EQ(drive->value<std::uint32_t>(0x1003, 1), 0x8130u);
}

TEST_F(DriveSupervisesMaster, ConsumerEntriesAreValidated) {
  ASSERT_TRUE(set_heartbeat_consumer(master->sdo(), 1, 1, 80, 250).ok());
  // The same producer on a second entry: 0x06040043.
  const SdoResult r = set_heartbeat_consumer(master->sdo(), 1, 2, 80, 300);
  EXPECT_EQ(r.abort_code, 0x06040043u);
  EXPECT_TRUE(set_heartbeat_consumer(master->sdo(), 1, 2, 81, 300).ok());
}

}  // namespace
}  // namespace exodyad::canopen::testing
