// The tick path allocates nothing: both masters (sync, read, write, torque commands, requests,
// events) and, inside their send(), the lockstep simulated nodes and plants, counted with a
// replaced global operator new over a second of ticks after start-up.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "counting_new.hpp"
#include "sim/sim_dyad.hpp"
#include "x2_fixture.hpp"

namespace exodyad::sim::testing {
namespace {

TEST(SimDyadAllocation, TickPathAllocatesNothing) {
  SimDyadConfig c = SimDyadConfig::defaults(EXODYAD_SOURCE_DIR "/hw/x2.urdf");
  SteppedClock clock;
  can::VirtualBus bus[4] = {can::VirtualBus("a"), can::VirtualBus("a-imu"), can::VirtualBus("b"),
                            can::VirtualBus("b-imu")};
  auto dyad = SimDyad::lockstep(c, {{{&bus[0], &bus[1]}, {&bus[2], &bus[3]}}}, clock);
  std::unique_ptr<can::VirtualBus::Endpoint> ep[4];
  for (int i = 0; i < 4; ++i) ep[i] = bus[i].open();
  devices::X2Device a(c.hw[0], *ep[0], ep[1].get()), b(c.hw[1], *ep[2], ep[3].get());
  devices::X2Device* both[] = {&a, &b};
  const devices::StartupResult r = devices::X2Device::start_up(both, clock);
  ASSERT_TRUE(r.ok) << r.message;
  a.start_strain_zeroing(100);

  std::size_t events = 0;
  g_counting = true;
  for (int k = 0; k < 333; ++k) {
    const canopen::Time t = clock.next_cycle();
    if (k == 150) {
      for (auto* d : both) d->enable(t);
    }
    if (k == 250) dyad->nodes(1).raise_drive_fault(0, 0x2310);  // EMCY + fault on the way
    if (k == 260) dyad->nodes(0).lose_frames(5, 18);
    for (auto* d : both) d->sync(t);
    for (auto* d : both) {
      const devices::X2Reading& m = d->read(can::Clock::time_point::min(), t);
      d->set_torque({-2 * m.qd[0], -2 * m.qd[1], -2 * m.qd[2], -2 * m.qd[3]});
    }
    for (auto* d : both) d->write(t);
    devices::X2Event e;
    for (auto* d : both)
      while (d->pop_event(e)) ++events;
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_GT(events, 0u);  // the path with events was exercised
  EXPECT_EQ(a.zeroing_state(), devices::ZeroingState::Done);
}

}  // namespace
}  // namespace exodyad::sim::testing
