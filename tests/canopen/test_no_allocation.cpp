// The tick path allocates nothing: SYNC, PDO encode/decode and dispatch,
// heartbeat, EMCY, CiA 402 tracking, on both master and slave side, counted
// with a replaced global operator new over a hundred lockstep ticks.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "canopen/cia402_drive.hpp"
#include "canopen/drive_setup.hpp"
#include "counting_new.hpp"
#include "fixture.hpp"

namespace exodyad::canopen::testing {
namespace {

class NoAllocation : public Lockstep {
 protected:
  NoAllocation() : drive_node(bus, drive_config()), handle(bus, handle_config(), handle_od()) {
    make_master();
    add(drive_node);
    add(handle);
    const DrivePdoLayout l = compact_drive_layout(1);
    drive_node->pdos().set_default(SlavePdos::Direction::Transmit, 1, l.status_torque);
    drive_node->pdos().set_default(SlavePdos::Direction::Transmit, 2, l.position_velocity);
    drive_node->pdos().set_default(SlavePdos::Direction::Receive, 1, l.command);
    PdoConfig buttons;
    buttons.cob_id = 0x189;
    buttons.transmission_type = 0xFF;
    buttons.event_time_ms = 10;
    buttons.mapping.add<std::uint8_t>(0x6000, 1);
    handle->pdos().set_default(SlavePdos::Direction::Transmit, 1, buttons);
    drive_node->boot(now);
    handle->boot(now);
    drive_node->set_value<std::uint32_t>(0x1016, 1, 0);
    status = &master->add_receive_pdo(0x181, l.status_torque.mapping);
    master->add_receive_pdo(0x281, l.position_velocity.mapping);
    master->add_receive_pdo(0x189, buttons.mapping);
    command = &master->add_transmit_pdo(0x201, l.command.mapping);
    drive = std::make_unique<Cia402Drive>(1, master->events());
    master->watch_heartbeat(1, 100ms, now);
    master->nmt().start(0);
  }
  static SlaveConfig drive_config() {
    SlaveConfig c;
    c.node_id = 1;
    c.cia402 = true;
    c.heartbeat_producer_ms = 20;
    return c;
  }
  static SlaveConfig handle_config() {
    SlaveConfig c;
    c.node_id = 9;
    return c;
  }
  static std::unique_ptr<ObjectDictionary> handle_od() {
    auto od = std::make_unique<ObjectDictionary>();
    od->add<std::uint8_t>(0x6000, 1, Access::RO, 0, "green button", true);
    return od;
  }
  void tick(int i) {
    now += 3ms;
    master->send_sync(now);
    master->process(now);
    drive->on_statusword(status->get<std::uint16_t>(0), now);
    command->set<std::uint16_t>(0, drive->controlword(now));
    command->set<std::int16_t>(1, static_cast<std::int16_t>(i));
    master->send(*command);
    handle->set_value<std::uint8_t>(0x6000, 1, static_cast<std::uint8_t>(i / 7));
    if (i == 50) drive_node->raise_fault(0x2310, 0x02, now);
    if (i == 60) drive->request(Cia402Goal::FaultReset, now);
    drive_node->tick(now);
    handle->tick(now);
    master->poll(now);
    Event e;
    while (master->events().pop(e)) {
    }
  }
  AttachedSlave drive_node, handle;
  ReceivePdo* status = nullptr;
  TransmitPdo* command = nullptr;
  std::unique_ptr<Cia402Drive> drive;
};

TEST_F(NoAllocation, HundredLockstepTicksAllocateNothing) {
  for (int i = 0; i < 5; ++i) tick(i);  // warm-up
  drive->request(Cia402Goal::OperationEnabled, now);
  spy.take();
  g_allocations = 0;
  g_counting = true;
  for (int i = 0; i < 100; ++i) tick(i);
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  // The counter itself works: one deliberate allocation is seen.
  g_counting = true;
  auto probe = std::make_unique<int>(1);
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 1);
  // The ticks did what they should: the fault happened and was reset.
  const auto emcy = spy.take(0x081);
  ASSERT_EQ(emcy.size(), 2u);
  EXPECT_EQ(get_u16(&emcy[0].data[0]), 0x2310);
  EXPECT_EQ(get_u16(&emcy[1].data[0]), 0x0000);
  EXPECT_EQ(drive->state(), Cia402State::SwitchOnDisabled);
}

}  // namespace
}  // namespace exodyad::canopen::testing
