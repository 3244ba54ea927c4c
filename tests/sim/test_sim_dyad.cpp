// The simulated dyad on CAN: both exos started together by their masters in lockstep,
// determinism (same seed -> the same frames on every bus), the real-time mode on queued
// endpoints with its own threads (an engine that stops leaves drives that stop by themselves),
// and bad configurations.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <thread>

#include "canopen/emcy.hpp"
#include "sim/sim_dyad.hpp"
#include "x2_fixture.hpp"

namespace exodyad::sim::testing {
namespace {

using ::testing::HasSubstr;

// FNV-1a over what is on the wire.
void hash_frame(std::uint64_t& h, const can::Frame& f) {
  const auto mix = [&h](std::uint8_t b) {
    h ^= b;
    h *= 0x100000001b3ULL;
  };
  for (int i = 0; i < 4; ++i) mix(static_cast<std::uint8_t>(f.id >> (8 * i)));
  mix(f.dlc);
  for (int i = 0; i < f.dlc; ++i) mix(f.data[i]);
}

struct LockstepDyad {
  explicit LockstepDyad(std::uint64_t seed) {
    SimDyadConfig c = SimDyadConfig::defaults(EXODYAD_SOURCE_DIR "/hw/x2.urdf");
    c.seed = seed;
    for (auto& p : c.plant) p.initial_phase = 0.1;
    dyad = SimDyad::lockstep(c, {{{&bus[0], &bus[1]}, {&bus[2], &bus[3]}}}, clock);
    for (int i = 0; i < 2; ++i) {
      ep[2 * i] = bus[2 * i].open();
      ep[2 * i + 1] = bus[2 * i + 1].open();
      dev[i] = std::make_unique<devices::X2Device>(c.hw[i], *ep[2 * i], ep[2 * i + 1].get());
    }
  }
  devices::StartupResult start_up() {
    devices::X2Device* both[] = {dev[0].get(), dev[1].get()};
    return devices::X2Device::start_up(both, clock);
  }
  void tick() {
    const canopen::Time t = clock.next_cycle();
    for (auto& d : dev) d->sync(t);
    for (auto& d : dev) d->read(can::Clock::time_point::min(), t);
    for (auto& d : dev) d->write(t);
  }

  SteppedClock clock;
  can::VirtualBus bus[4] = {can::VirtualBus("a"), can::VirtualBus("a-imu"), can::VirtualBus("b"),
                            can::VirtualBus("b-imu")};
  Spy spy[4] = {Spy(bus[0]), Spy(bus[1]), Spy(bus[2]), Spy(bus[3])};
  std::unique_ptr<SimDyad> dyad;
  std::unique_ptr<can::VirtualBus::Endpoint> ep[4];
  std::unique_ptr<devices::X2Device> dev[2];
};

std::uint64_t run_and_hash(std::uint64_t seed, std::size_t& frames) {
  LockstepDyad d(seed);
  const devices::StartupResult r = d.start_up();
  EXPECT_TRUE(r.ok) << r.message;
  for (auto& dev : d.dev) dev->enable(d.clock.now());
  for (int k = 0; k < 300; ++k) {
    // A little torque that depends on the measurements, so the plant's state feeds back.
    for (auto& dev : d.dev) {
      const devices::X2Reading& m = dev->reading();
      dev->set_torque({-5 * m.qd[0], -5 * m.qd[1], -5 * m.qd[2], -5 * m.qd[3]});
    }
    d.tick();
  }
  std::uint64_t h = 0xcbf29ce484222325ULL;
  frames = 0;
  for (Spy& s : d.spy)
    for (const can::Frame& f : s.take()) {
      hash_frame(h, f);
      ++frames;
    }
  return h;
}

TEST(SimDyadLockstep, SameSeedSameFrames) {
  std::size_t n1 = 0, n2 = 0, n3 = 0;
  const std::uint64_t a = run_and_hash(3, n1);
  const std::uint64_t b = run_and_hash(3, n2);
  const std::uint64_t c = run_and_hash(4, n3);
  // 300 ticks x (2 exos x (20 main-bus frames + 5 IMU frames)) at least.
  EXPECT_GT(n1, 300u * 50u);
  EXPECT_EQ(n1, n2);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);  // the sensors' noise follows the seed
}

TEST(SimDyadLockstep, BothExosStartTogetherAndWalk) {
  LockstepDyad d(1);
  const devices::StartupResult r = d.start_up();
  ASSERT_TRUE(r.ok) << r.message;
  for (auto& dev : d.dev) EXPECT_TRUE(dev->switched_on());
  double lo[2] = {1e9, 1e9}, hi[2] = {-1e9, -1e9};
  for (int k = 0; k < 600; ++k) {  // 1.8 s
    d.tick();
    for (int i = 0; i < 2; ++i) {
      const devices::X2Reading& m = d.dev[i]->reading();
      ASSERT_EQ(m.missing_mask, 0u) << "exo " << i << " tick " << k;
      EXPECT_NEAR(m.q[0], d.dyad->exo(i).sensors().joint_position[0], 1e-9);
      lo[i] = std::min(lo[i], m.q[0]);
      hi[i] = std::max(hi[i], m.q[0]);
    }
    EXPECT_EQ(d.dyad->nodes(0).steps(), d.dyad->nodes(1).steps());
  }
  // The users walk (the hips move, even in unpowered exos) and are not the same person.
  for (int i = 0; i < 2; ++i) EXPECT_GT(hi[i] - lo[i], 0.05) << "exo " << i;
  EXPECT_NE(d.dev[0]->reading().q[0], d.dev[1]->reading().q[0]);
}

TEST(SimDyadLockstep, BusOffInjectedOnTheNodesSide) {
  LockstepDyad d(1);
  ASSERT_TRUE(d.start_up().ok);
  d.dyad->inject_bus_state(1, devices::Channel::Main, can::BusState::BusOff);
  for (int k = 0; k < 5; ++k) d.tick();
  EXPECT_TRUE(d.dev[1]->reading().missing_fault);
  EXPECT_FALSE(d.dev[0]->reading().missing_fault);
  EXPECT_EQ(d.dev[1]->reading().missing_mask & (1u << devices::kSlotImu), 0u);
}

TEST(SimDyadConfigTest, BadConfigurationsAreNamed) {
  SimDyadConfig c = SimDyadConfig::defaults(EXODYAD_SOURCE_DIR "/hw/x2.urdf");
  c.hw[1].name = c.hw[0].name;  // "A"
  try {
    c.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("both exos are named 'A'"));
  }
  c = SimDyadConfig::defaults(EXODYAD_SOURCE_DIR "/hw/x2.urdf");
  c.control_period = 0;
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = SimDyadConfig::defaults(EXODYAD_SOURCE_DIR "/hw/x2.urdf");
  SteppedClock clock;
  can::VirtualBus a("a"), b("b");
  try {
    SimDyad::lockstep(c, {{{&a, nullptr}, {&b, nullptr}}}, clock);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("exo A: imu.separate_channel is set but no IMU bus"));
  }
}

TEST(SimDyadLockstep, ImuSharingTheMainBus) {
  SimDyadConfig c = SimDyadConfig::defaults(EXODYAD_SOURCE_DIR "/hw/x2.urdf");
  for (auto& h : c.hw) h.imu.separate_channel = false;
  SteppedClock clock;
  can::VirtualBus a("a"), b("b");
  auto dyad = SimDyad::lockstep(c, {{{&a, nullptr}, {&b, nullptr}}}, clock);
  auto ea = a.open(), eb = b.open();
  devices::X2Device da(c.hw[0], *ea), db(c.hw[1], *eb);
  devices::X2Device* both[] = {&da, &db};
  const devices::StartupResult r = devices::X2Device::start_up(both, clock);
  ASSERT_TRUE(r.ok) << r.message;
  for (int k = 0; k < 10; ++k) {
    const canopen::Time t = clock.next_cycle();
    da.sync(t);
    const devices::X2Reading& m = da.read(can::Clock::time_point::min(), t);
    da.write(t);
    EXPECT_EQ(m.missing_mask, 0u);
    EXPECT_NEAR(m.imu_quaternion_wxyz[0], dyad->exo(0).sensors().imu_orientation.w(), 1e-7);
  }
}

// ---------------------------------------------------------------- real time

class WallClock final : public devices::StartupClock {
 public:
  canopen::Time now() const override { return can::Clock::now(); }
  canopen::Time next_cycle() override {
    next_ = std::max(next_ + 3ms, can::Clock::now());
    std::this_thread::sleep_until(next_);
    return next_;
  }
  canopen::Duration period() const override { return 3ms; }

 private:
  canopen::Time next_ = can::Clock::now();
};

// Also: the users stand while their exos start up, and B, whose torque is enabled, walks then;
// A, whose drives stay switched on, keeps standing.
TEST(SimDyadRealTime, EngineStopsAndTheDrivesStopByThemselves) {
  SimDyadConfig c = SimDyadConfig::defaults(EXODYAD_SOURCE_DIR "/hw/x2.urdf");
  for (auto& p : c.plant) p.walking = false;
  can::VirtualBus bus[4] = {can::VirtualBus("a"), can::VirtualBus("a-imu"), can::VirtualBus("b"),
                            can::VirtualBus("b-imu")};
  std::unique_ptr<can::VirtualBus::Endpoint> sim_ep[4], ep[4];
  for (int i = 0; i < 4; ++i) {
    sim_ep[i] = bus[i].open();
    ep[i] = bus[i].open();
  }
  auto spy = bus[2].open(1 << 16);
  auto dyad = SimDyad::real_time(
      c, {{{sim_ep[0].get(), sim_ep[1].get()}, {sim_ep[2].get(), sim_ep[3].get()}}});
  devices::X2Device da(c.hw[0], *ep[0], ep[1].get()), db(c.hw[1], *ep[2], ep[3].get());
  dyad->start();
  EXPECT_TRUE(dyad->waiting_for_torque(0));
  EXPECT_TRUE(dyad->waiting_for_torque(1));
  WallClock clock;
  devices::X2Device* both[] = {&da, &db};
  const devices::StartupResult r = devices::X2Device::start_up(both, clock);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_TRUE(dyad->waiting_for_torque(1));  // switched on is not torque on
  db.enable(clock.now());
  std::uint64_t fresh = 0;
  for (int k = 0; k < 60; ++k) {
    const canopen::Time t = clock.next_cycle();
    for (auto* d : both) d->sync(t);
    for (auto* d : both) fresh += d->read(can::Clock::now() + 2ms, t).missing_mask == 0;
    for (auto* d : both) d->write(t);
  }
  EXPECT_GT(fresh, 60u);  // most cycles complete (timing is not asserted)
  EXPECT_TRUE(db.reading().all_operation_enabled);
  EXPECT_TRUE(dyad->waiting_for_torque(0));
  EXPECT_FALSE(dyad->waiting_for_torque(1));
  // The engine stops: the drives of B must report their heartbeat fault (EMCY 0x8130) by
  // themselves; wait for it on the bus (generously, this is wall-clock time).
  can::Frame f;
  while (spy->try_receive(f) == can::ReceiveStatus::Frame) {
  }
  int tripped = 0;
  const auto deadline = can::Clock::now() + 3s;
  while (tripped < 4 && spy->receive(f, deadline) == can::ReceiveStatus::Frame) {
    canopen::Emergency e;
    if (canopen::decode_emcy(f, e) && e.code == canopen::emcy_code::kHeartbeat && e.node <= 4)
      ++tripped;
  }
  EXPECT_EQ(tripped, 4);
  dyad->stop();
  EXPECT_FALSE(dyad->running());
}

}  // namespace
}  // namespace exodyad::sim::testing
