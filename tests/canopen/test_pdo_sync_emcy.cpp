// PDOs (mapping, wire format, configuration through SDO, transmission types),
// SYNC and EMCY: golden frames from CiA 301 7.2.2, 7.2.5 and 7.2.7.
#include <gtest/gtest.h>

#include "canopen/drive_setup.hpp"
#include "canopen/emcy.hpp"
#include "canopen/pdo.hpp"
#include "canopen/pdo_config.hpp"
#include "canopen/sync.hpp"
#include "fixture.hpp"

namespace exodyad::canopen::testing {
namespace {

using Dir = SlavePdos::Direction;

TEST(PdoWire, EncodesLittleEndianInMappingOrder) {
  const PdoMapping m{{0x6064, 0, 32}, {0x606C, 0, 32}};
  PdoValues v{};
  v[0] = to_raw<std::int32_t>(250880);  // 90 deg in the X2's drive counts: 0x0003D400
  v[1] = to_raw<std::int32_t>(-12345);  // 0xFFFFCFC7
  can::Frame f;
  encode_pdo(0x285, m, v, f);
  EXPECT_EQ(f, frame(0x285, {0x00, 0xD4, 0x03, 0x00, 0xC7, 0xCF, 0xFF, 0xFF}));
  PdoValues back{};
  ASSERT_TRUE(decode_pdo(m, f, back));
  EXPECT_EQ(from_raw<std::int32_t>(back[0]), 250880);
  EXPECT_EQ(from_raw<std::int32_t>(back[1]), -12345);
}

TEST(PdoWire, MixedSizesAndShortFrames) {
  const PdoMapping m{{0x6041, 0, 16}, {0x6077, 0, 16}, {0x1001, 0, 8}};
  EXPECT_EQ(m.bytes(), 5u);
  PdoValues v{};
  v[0] = 0x0237;
  v[1] = to_raw<std::int16_t>(-100);  // 0xFF9C
  v[2] = 0x11;
  can::Frame f;
  encode_pdo(0x185, m, v, f);
  EXPECT_EQ(f, frame(0x185, {0x37, 0x02, 0x9C, 0xFF, 0x11}));
  can::Frame shorter = f;
  shorter.dlc = 4;
  PdoValues back{};
  EXPECT_FALSE(decode_pdo(m, shorter, back));
  can::Frame longer = f;
  longer.dlc = 8;
  EXPECT_TRUE(decode_pdo(m, longer, back));  // extra bytes ignored
  EXPECT_EQ(from_raw<std::int16_t>(back[1]), -100);
}

TEST(PdoWire, MappingRejectsWhatDoesNotFit) {
  PdoMapping m;
  EXPECT_THROW(m.add(0x6041, 0, 12), std::invalid_argument);  // sub-byte sizes unsupported
  m.add<std::int32_t>(0x6064).add<std::int32_t>(0x606C);
  EXPECT_THROW(m.add<std::uint8_t>(0x1001), std::invalid_argument);  // 72 bits
  EXPECT_EQ((PdoEntry{0x6041, 0, 16}.value()), 0x60410010u);
  EXPECT_EQ(PdoEntry::from_value(0x60770010u), (PdoEntry{0x6077, 0, 16}));
}

TEST(Sync, GoldenFramesWithAndWithoutCounter) {
  SyncProducer plain;
  EXPECT_EQ(plain.next(), frame(0x080, {}));
  SyncProducer counted(0x080, 3);
  EXPECT_EQ(counted.next(), frame(0x080, {1}));
  EXPECT_EQ(counted.next(), frame(0x080, {2}));
  EXPECT_EQ(counted.next(), frame(0x080, {3}));
  EXPECT_EQ(counted.next(), frame(0x080, {1}));  // wraps after the overflow value
  EXPECT_THROW(SyncProducer(0x080, 1), std::invalid_argument);
  EXPECT_THROW(SyncProducer(0x080, 241), std::invalid_argument);
  std::uint8_t c = 0;
  EXPECT_EQ(decode_sync(frame(0x080, {7}), 0x080, c), SyncDecode::Sync);
  EXPECT_EQ(c, 7);
  EXPECT_EQ(decode_sync(frame(0x080, {1, 2}), 0x080, c), SyncDecode::BadLength);
  EXPECT_EQ(decode_sync(frame(0x081, {}), 0x080, c), SyncDecode::NotSync);
}

TEST(Emcy, GoldenFrameAndDecode) {
  const Emergency e{3,
                    0x2310,
                    error_register::kGeneric | error_register::kCurrent,
                    {0xDE, 0xAD, 0xBE, 0xEF, 0x01}};
  const can::Frame f = emcy_frame(e);
  EXPECT_EQ(f, frame(0x083, {0x10, 0x23, 0x03, 0xDE, 0xAD, 0xBE, 0xEF, 0x01}));
  Emergency d;
  ASSERT_TRUE(decode_emcy(f, d));
  EXPECT_EQ(d.node, 3);
  EXPECT_EQ(d.code, 0x2310);
  EXPECT_EQ(d.error_register, 0x03);
  EXPECT_EQ(d.vendor, (std::array<std::uint8_t, 5>{0xDE, 0xAD, 0xBE, 0xEF, 0x01}));
  EXPECT_FALSE(d.is_reset());
  EXPECT_STREQ(emcy_code_text(0x2310), "Current, CANopen device output side");
  EXPECT_STREQ(emcy_code_text(0x8130), "Life guard error or heartbeat error");
  EXPECT_STREQ(emcy_code_text(0x0000), "Error reset or no error");
  EXPECT_STREQ(emcy_code_text(0xFF42), "Device specific");
  // Truncated: code and register still decoded; the SYNC id is not an EMCY.
  ASSERT_TRUE(decode_emcy(frame(0x0FF, {0x00, 0x00, 0x00}), d));
  EXPECT_TRUE(d.is_reset());
  EXPECT_EQ(d.node, 127);
  EXPECT_FALSE(decode_emcy(frame(0x080, {0x10, 0x23, 0x03}), d));
  EXPECT_FALSE(decode_emcy(frame(0x083, {0x10, 0x23}), d));
}

// ---- a node with application objects, configured from the master ----

std::unique_ptr<ObjectDictionary> sensor_objects() {
  auto od = std::make_unique<ObjectDictionary>();
  od->add<std::int32_t>(0x2100, 1, Access::RO, 0, "strain raw", true);
  od->add<std::int32_t>(0x2100, 2, Access::RO, 0, "strain aux", true);
  od->add<std::int16_t>(0x2200, 0, Access::RW, 0, "setpoint", true);
  od->add<std::uint16_t>(0x2201, 0, Access::RW, 0, "command", true);
  od->add<std::uint8_t>(0x2300, 0, Access::RO, 0, "buttons", true);
  od->add<std::uint32_t>(0x2400, 0, Access::RW, 0, "not mappable");
  return od;
}

class Pdo : public Lockstep {
 protected:
  Pdo() : node(bus, config(), sensor_objects()) {
    make_master();
    add(node);
    node->boot(now);
    spy.take();
  }
  static SlaveConfig config() {
    SlaveConfig c;
    c.node_id = 17;
    return c;
  }
  PdoConfig strain_tpdo() const {
    PdoConfig c;
    c.cob_id = 0x191;
    c.transmission_type = 1;
    c.mapping.add<std::int32_t>(0x2100, 1).add<std::int32_t>(0x2100, 2);
    return c;
  }
  AttachedSlave node;
};

TEST_F(Pdo, ConfiguredThroughSdoThenSentOnEverySyncWhenOperational) {
  const SdoResult r = configure_pdo(master->sdo(), 17, PdoDirection::Transmit, 1, strain_tpdo());
  ASSERT_TRUE(r.ok()) << r.message();
  // The procedure of CiA 301: invalidate, type, mapping 0, entries, mapping n, validate.
  const auto f = spy.take(0x611);
  ASSERT_EQ(f.size(), 7u);
  EXPECT_EQ(f[0], frame(0x611, {0x40, 0x00, 0x18, 0x01, 0, 0, 0, 0}));  // read COB-ID (invalid)
  EXPECT_EQ(f[1], frame(0x611, {0x2F, 0x00, 0x18, 0x02, 0x01, 0, 0, 0}));
  EXPECT_EQ(f[2], frame(0x611, {0x2F, 0x00, 0x1A, 0x00, 0x00, 0, 0, 0}));
  EXPECT_EQ(f[3], frame(0x611, {0x23, 0x00, 0x1A, 0x01, 0x20, 0x01, 0x00, 0x21}));  // 0x21000120
  EXPECT_EQ(f[4], frame(0x611, {0x23, 0x00, 0x1A, 0x02, 0x20, 0x02, 0x00, 0x21}));
  EXPECT_EQ(f[5], frame(0x611, {0x2F, 0x00, 0x1A, 0x00, 0x02, 0, 0, 0}));
  EXPECT_EQ(f[6], frame(0x611, {0x23, 0x00, 0x18, 0x01, 0x91, 0x01, 0x00, 0x00}));  // bit 31 clear
  EXPECT_TRUE(node->pdos().tpdo_valid(1));

  ReceivePdo& rx = master->add_receive_pdo(0x191, strain_tpdo().mapping);
  node->set_value<std::int32_t>(0x2100, 1, 1500);
  node->set_value<std::int32_t>(0x2100, 2, -2);
  master->send_sync(now);  // pre-operational: no PDO
  master->process(now);
  EXPECT_FALSE(master->received_this_cycle(rx));
  master->nmt().start(17);
  master->send_sync(now);  // lockstep: the TPDO is queued when send returns
  master->process(now);
  ASSERT_TRUE(master->received_this_cycle(rx));
  EXPECT_EQ(rx.get<std::int32_t>(0), 1500);
  EXPECT_EQ(rx.get<std::int32_t>(1), -2);
  const auto wire = spy.take(0x191);
  ASSERT_EQ(wire.size(), 1u);
  EXPECT_EQ(wire[0], frame(0x191, {0xDC, 0x05, 0, 0, 0xFE, 0xFF, 0xFF, 0xFF}));
  master->nmt().stop(17);
  master->send_sync(now);
  master->process(now);
  EXPECT_FALSE(master->received_this_cycle(rx));
}

TEST_F(Pdo, ConfigurationAbortsFollowTheMappingRules) {
  ASSERT_TRUE(configure_pdo(master->sdo(), 17, PdoDirection::Transmit, 1, strain_tpdo()).ok());
  SdoClient& sdo = master->sdo();
  // Remapping a valid PDO is refused until its COB-ID is invalidated (unsupported access, as the
  // X2's Copley drives answer).
  EXPECT_EQ(sdo.write<std::uint8_t>(17, 0x1A00, 0, 0).abort_code, 0x06010000u);
  // Changing the id of a valid PDO.
  EXPECT_EQ(sdo.write<std::uint32_t>(17, 0x1800, 1, 0x192).abort_code, 0x06090030u);
  // A reserved id (the SDO range).
  EXPECT_TRUE(disable_pdo(sdo, 17, PdoDirection::Transmit, 1).ok());
  EXPECT_EQ(sdo.write<std::uint32_t>(17, 0x1800, 1, 0x591).abort_code, 0x06090030u);
  // Entries only while sub 0 is 0.
  EXPECT_EQ(sdo.write<std::uint32_t>(17, 0x1A00, 1, 0x21000120).abort_code, 0x06010000u);
  ASSERT_TRUE(sdo.write<std::uint8_t>(17, 0x1A00, 0, 0).ok());
  EXPECT_EQ(sdo.write<std::uint32_t>(17, 0x1A00, 1, 0x24000020).abort_code, 0x06040041u);
  EXPECT_EQ(sdo.write<std::uint32_t>(17, 0x1A00, 1, 0x21000110).abort_code, 0x06040041u);  // size
  EXPECT_EQ(sdo.write<std::uint32_t>(17, 0x1A00, 1, 0x29990020).abort_code, 0x06020000u);
  // Three int32: 96 bits.
  ASSERT_TRUE(sdo.write<std::uint32_t>(17, 0x1A00, 3, 0x21000120).ok());
  EXPECT_EQ(sdo.write<std::uint8_t>(17, 0x1A00, 0, 3).abort_code, 0x06040042u);
  EXPECT_EQ(sdo.write<std::uint8_t>(17, 0x1A00, 0, 9).abort_code, 0x06090031u);
  // Transmission types 0xFC/0xFD (RTR) and the reserved 241..251 are refused.
  EXPECT_EQ(sdo.write<std::uint8_t>(17, 0x1800, 2, 0xFD).abort_code, 0x06090030u);
  EXPECT_EQ(sdo.write<std::uint8_t>(17, 0x1800, 2, 241).abort_code, 0x06090030u);
  // An RPDO has no inhibit time (sub 3).
  EXPECT_EQ(sdo.write<std::uint16_t>(17, 0x1400, 3, 10).abort_code, 0x06090011u);
}

TEST_F(Pdo, TransmissionTypeNSendsOnEveryNthSync) {
  PdoConfig c = strain_tpdo();
  c.transmission_type = 3;
  node->pdos().set_default(Dir::Transmit, 1, c);
  master->nmt().start(17);
  spy.take();
  for (int i = 0; i < 9; ++i) master->send_sync(now);
  EXPECT_EQ(spy.take(0x191).size(), 3u);
}

TEST_F(Pdo, SynchronousRpdoAppliesAtTheNextSyncEventRpdoAtOnce) {
  PdoConfig sync_rpdo;
  sync_rpdo.cob_id = 0x211;
  sync_rpdo.transmission_type = 1;
  sync_rpdo.mapping.add<std::int16_t>(0x2200);
  PdoConfig event_rpdo;
  event_rpdo.cob_id = 0x311;
  event_rpdo.transmission_type = 0xFF;
  event_rpdo.mapping.add<std::uint16_t>(0x2201);
  ASSERT_TRUE(configure_pdo(master->sdo(), 17, PdoDirection::Receive, 1, sync_rpdo).ok());
  ASSERT_TRUE(configure_pdo(master->sdo(), 17, PdoDirection::Receive, 2, event_rpdo).ok());
  master->nmt().start(17);
  TransmitPdo& a = master->add_transmit_pdo(0x211, sync_rpdo.mapping);
  TransmitPdo& b = master->add_transmit_pdo(0x311, event_rpdo.mapping);
  a.set<std::int16_t>(0, -300);
  b.set<std::uint16_t>(0, 0xBEEF);
  spy.take();
  master->send(a);
  master->send(b);
  EXPECT_EQ(spy.take(),
            (std::vector<can::Frame>{frame(0x211, {0xD4, 0xFE}), frame(0x311, {0xEF, 0xBE})}));
  EXPECT_EQ(node->value<std::int16_t>(0x2200), 0);  // waits for SYNC
  EXPECT_EQ(node->value<std::uint16_t>(0x2201), 0xBEEF);
  master->send_sync(now);
  EXPECT_EQ(node->value<std::int16_t>(0x2200), -300);
}

TEST_F(Pdo, ShortRpdoRaisesEmcy8210AndShortTpdoIsReportedByTheMaster) {
  PdoConfig c;
  c.cob_id = 0x211;
  c.mapping.add<std::uint16_t>(0x2201).add<std::int16_t>(0x2200);
  c.transmission_type = 0xFF;
  node->pdos().set_default(Dir::Receive, 1, c);
  master->nmt().start(17);
  spy.take();
  master_ep->send(frame(0x211, {0x01, 0x02, 0x03}));  // 3 of 4 bytes
  const auto emcy = spy.take(0x091);
  ASSERT_EQ(emcy.size(), 1u);
  EXPECT_EQ(emcy[0], frame(0x091, {0x10, 0x82, 0x11, 0, 0, 0, 0, 0}));
  EXPECT_EQ(node->value<std::uint16_t>(0x2201), 0);

  master->add_receive_pdo(0x191, strain_tpdo().mapping);
  master->dispatch(frame(0x191, {1, 2, 3, 4}), now);
  Event e;
  bool seen = false;
  while (master->events().pop(e)) seen |= e.kind == EventKind::PdoLengthError && e.value == 0x191;
  EXPECT_TRUE(seen);
}

TEST_F(Pdo, EventDrivenTpdoHonoursChangeInhibitAndEventTimer) {
  PdoConfig c;
  c.cob_id = 0x189;  // the X2 handle's COB (node 9)
  c.transmission_type = 0xFF;
  c.inhibit_time_100us = 100;  // 10 ms
  c.event_time_ms = 100;
  c.mapping.add<std::uint8_t>(0x2300);
  node->pdos().set_default(Dir::Transmit, 1, c);
  master->nmt().start(17);
  step(1ms);
  EXPECT_EQ(spy.take(0x189).size(), 1u);  // first transmission
  step(1ms);
  EXPECT_TRUE(spy.take(0x189).empty());  // no change
  node->set_value<std::uint8_t>(0x2300, 0, 1);
  step(1ms);  // 2 ms after the last frame: inhibited
  EXPECT_TRUE(spy.take(0x189).empty());
  for (int i = 0; i < 8; ++i) step(1ms);  // 10 ms after: sent
  EXPECT_EQ(spy.take(0x189), std::vector<can::Frame>{frame(0x189, {0x01})});
  for (int i = 0; i < 99; ++i) step(1ms);
  EXPECT_TRUE(spy.take(0x189).empty());
  step(1ms);  // event timer: 100 ms without a change
  EXPECT_EQ(spy.take(0x189), std::vector<can::Frame>{frame(0x189, {0x01})});
}

TEST_F(Pdo, RpdoDeadlineMonitoringRaisesEmcy8250) {
  PdoConfig c;
  c.cob_id = 0x211;
  c.transmission_type = 0xFF;
  c.event_time_ms = 20;
  c.mapping.add<std::int16_t>(0x2200);
  node->pdos().set_default(Dir::Receive, 1, c);
  master->nmt().start(17);
  step(50ms);
  EXPECT_TRUE(spy.take(0x091).empty());  // monitoring starts with the first RPDO
  master_ep->send(frame(0x211, {1, 0}));
  step(20ms);
  EXPECT_TRUE(spy.take(0x091).empty());
  step(1ms);
  EXPECT_EQ(spy.take(0x091),
            std::vector<can::Frame>{frame(0x091, {0x50, 0x82, 0x11, 0, 0, 0, 0, 0})});
}

TEST_F(Pdo, ResetCommunicationRestoresTheDefaultMapping) {
  node->pdos().set_default(Dir::Transmit, 1, strain_tpdo());
  ASSERT_TRUE(disable_pdo(master->sdo(), 17, PdoDirection::Transmit, 1).ok());
  EXPECT_FALSE(node->pdos().tpdo_valid(1));
  master->nmt().reset_communication(17);
  EXPECT_TRUE(node->pdos().tpdo_valid(1));
  EXPECT_EQ(node->value<std::uint32_t>(0x1800, 1), 0x191u);
}

TEST_F(Pdo, SetDefaultRejectsBadMappingsNamingThePdo) {
  PdoConfig c = strain_tpdo();
  c.mapping = PdoMapping{{0x2400, 0, 32}};
  try {
    node->pdos().set_default(Dir::Transmit, 2, c);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "TPDO 2 object 0x2400:00 is not PDO-mappable");
  }
  c.mapping = PdoMapping{{0x2100, 1, 16}};
  EXPECT_THROW(node->pdos().set_default(Dir::Transmit, 2, c), std::invalid_argument);
  EXPECT_THROW(node->pdos().set_default(Dir::Transmit, 5, strain_tpdo()), std::invalid_argument);
}

TEST_F(Pdo, MasterRegistrationRejectsDuplicates) {
  master->add_receive_pdo(0x191, strain_tpdo().mapping);
  EXPECT_THROW(master->add_receive_pdo(0x191, strain_tpdo().mapping), std::invalid_argument);
  EXPECT_THROW(master->add_receive_pdo(0x800, strain_tpdo().mapping), std::invalid_argument);
}

TEST_F(Pdo, EmcyConsumerReportsErrorAndReset) {
  master->nmt().start(17);
  node->raise_emcy(0x5000, 0, {1, 2, 3, 4, 5});
  node->clear_errors();
  master->process(now);
  Event e;
  ASSERT_TRUE(master->events().pop(e));  // boot-up
  ASSERT_TRUE(master->events().pop(e));
  EXPECT_EQ(e.kind, EventKind::Emergency);
  EXPECT_EQ(e.node, 17);
  EXPECT_EQ(e.code, 0x5000);
  EXPECT_EQ(e.error_register, error_register::kGeneric);
  EXPECT_EQ(e.vendor, (std::array<std::uint8_t, 5>{1, 2, 3, 4, 5}));
  ASSERT_TRUE(master->events().pop(e));
  EXPECT_EQ(e.kind, EventKind::EmergencyReset);
  EXPECT_FALSE(master->error_active(17));
  EXPECT_EQ(spy.take(0x091).back(), frame(0x091, {0, 0, 0, 0, 0, 0, 0, 0}));
}

TEST_F(Pdo, SyncWithWrongLengthRaisesEmcy8240) {
  master->nmt().start(17);
  spy.take();
  master_ep->send(frame(0x080, {1, 2}));
  EXPECT_EQ(spy.take(0x091),
            std::vector<can::Frame>{frame(0x091, {0x40, 0x82, 0x11, 0, 0, 0, 0, 0})});
}

TEST(DriveLayout, CompactMappingMatchesTheDesign) {
  const DrivePdoLayout l = compact_drive_layout(3);
  EXPECT_EQ(l.status_torque.cob_id, 0x183u);
  EXPECT_EQ(l.status_torque.mapping, (PdoMapping{{0x6041, 0, 16}, {0x6077, 0, 16}}));
  EXPECT_EQ(l.position_velocity.cob_id, 0x283u);
  EXPECT_EQ(l.position_velocity.mapping, (PdoMapping{{0x6064, 0, 32}, {0x606C, 0, 32}}));
  EXPECT_EQ(l.command.cob_id, 0x203u);
  EXPECT_EQ(l.command.mapping, (PdoMapping{{0x6040, 0, 16}, {0x6071, 0, 16}}));
}

}  // namespace
}  // namespace exodyad::canopen::testing
