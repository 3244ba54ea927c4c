#pragma once
// One simulated X2 (X2Nodes around a SimulatedExo) in lockstep on in-process VirtualBuses (main
// and IMU channel), its master (devices::X2Device) on other endpoints of the same buses, and a
// stepped clock shared by both sides.
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <vector>

#include "can/virtual_bus.hpp"
#include "canopen/fixture.hpp"
#include "devices/x2_device.hpp"
#include "sim/x2_nodes.hpp"

namespace exodyad::sim::testing {

using namespace std::chrono_literals;
using devices::X2Event;
using devices::X2EventKind;

class SteppedClock final : public canopen::TimeSource, public devices::StartupClock {
 public:
  explicit SteppedClock(canopen::Duration period = 3ms) : period_(period) {}
  canopen::Time now() const override { return t_; }
  canopen::Time next_cycle() override { return t_ += period_; }
  canopen::Duration period() const override { return period_; }
  void advance(canopen::Duration d) { t_ += d; }

 private:
  canopen::Duration period_;
  canopen::Time t_ = canopen::Time{} + std::chrono::hours(1);
};

inline SimulatedExoConfig test_plant(bool walking = false, std::uint64_t seed = 7) {
  SimulatedExoConfig c;
  c.urdf = EXODYAD_SOURCE_DIR "/hw/x2.urdf";
  c.walking = walking;
  c.seed = seed;
  return c;
}

using canopen::testing::Spy;  // every frame on a bus, in order

class OneExo : public ::testing::Test {
 protected:
  OneExo() { hw.name = "A"; }

  // Builds both sides (call after adjusting hw / plant); the nodes power on with `firmware`.
  // `first`: a sink on the main bus ahead of the nodes, which sees a request before the answer
  // its delivery causes (a recorder of the wire's order).
  void build(const X2Firmware& firmware = {}, can::FrameSink* first = nullptr) {
    match_sensors_to(hw, plant.sensors);
    exo = std::make_unique<SimulatedExo>(plant, user);
    if (first) first_main = main.attach(*first);
    nodes = std::make_unique<X2Nodes>(hw, *exo, clock, NodesMode::Lockstep, 11, firmware);
    nodes_main = main.attach(*nodes);
    nodes_imu = imu.attach(nodes->imu());
    nodes->connect(*nodes_main, nodes_imu.get());
    master_main = main.open();
    master_imu = imu.open();
    dev = std::make_unique<devices::X2Device>(hw, *master_main, master_imu.get());
    nodes->power_on(clock.now());
  }
  void start_up() {
    const devices::StartupResult r = dev->start_up(clock);
    ASSERT_TRUE(r.ok) << r.message;
  }
  // One engine tick.
  const devices::X2Reading& tick() {
    const canopen::Time t = clock.next_cycle();
    dev->sync(t);
    const devices::X2Reading& r = dev->read(can::Clock::time_point::min(), t);
    dev->write(t);
    return r;
  }
  void ticks(int n) {
    for (int i = 0; i < n; ++i) tick();
  }
  std::vector<X2Event> events() {
    std::vector<X2Event> out;
    X2Event e;
    while (dev->pop_event(e)) out.push_back(e);
    return out;
  }
  static std::vector<X2Event> of_kind(const std::vector<X2Event>& all, X2EventKind k) {
    std::vector<X2Event> out;
    for (const X2Event& e : all)
      if (e.kind == k) out.push_back(e);
    return out;
  }
  void enable() {
    dev->enable(clock.now());
    for (int i = 0; i < 10 && !dev->reading().all_operation_enabled; ++i) tick();
    ASSERT_TRUE(dev->reading().all_operation_enabled);
  }

  devices::X2Config hw;
  SimulatedExoConfig plant = test_plant();
  UserProfile user;
  SteppedClock clock;
  can::VirtualBus main{"x2-a"}, imu{"x2-a-imu"};
  std::unique_ptr<SimulatedExo> exo;
  std::unique_ptr<X2Nodes> nodes;
  std::unique_ptr<can::VirtualBus::Endpoint> first_main, nodes_main, nodes_imu, master_main,
      master_imu;
  std::unique_ptr<devices::X2Device> dev;
};

}  // namespace exodyad::sim::testing
