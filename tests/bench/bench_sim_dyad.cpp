// Lockstep speed of the simulated dyad through the whole CANopen stack: one tick = SYNC, TPDOs,
// IMU poll and reply, decoding, RPDOs and heartbeats for both exos, with the plants stepped by
// the simulated nodes. Reported as simulated seconds per wall second ("x_realtime"; the
// simulated dyad's goal is >= 50 with the engine included).
#include <benchmark/benchmark.h>

#include <memory>

#include "can/virtual_bus.hpp"
#include "devices/x2_device.hpp"
#include "sim/sim_dyad.hpp"

namespace {

using namespace exodyad;

class Clock final : public canopen::TimeSource, public devices::StartupClock {
 public:
  canopen::Time now() const override { return t_; }
  canopen::Time next_cycle() override { return t_ += std::chrono::milliseconds(3); }
  canopen::Duration period() const override { return std::chrono::milliseconds(3); }

 private:
  canopen::Time t_{};
};

void BM_LockstepDyadTick(benchmark::State& state) {
  sim::SimDyadConfig c = sim::SimDyadConfig::defaults(EXODYAD_SOURCE_DIR "/hw/x2.urdf");
  Clock clock;
  can::VirtualBus bus[4] = {can::VirtualBus("a"), can::VirtualBus("a-imu"), can::VirtualBus("b"),
                            can::VirtualBus("b-imu")};
  auto dyad = sim::SimDyad::lockstep(c, {{{&bus[0], &bus[1]}, {&bus[2], &bus[3]}}}, clock);
  std::unique_ptr<can::VirtualBus::Endpoint> ep[4];
  for (int i = 0; i < 4; ++i) ep[i] = bus[i].open();
  devices::X2Device a(c.hw[0], *ep[0], ep[1].get()), b(c.hw[1], *ep[2], ep[3].get());
  devices::X2Device* both[] = {&a, &b};
  if (!devices::X2Device::start_up(both, clock).ok) {
    state.SkipWithError("start-up failed");
    return;
  }
  for (auto* d : both) d->enable(clock.now());
  for (auto _ : state) {
    const canopen::Time t = clock.next_cycle();
    for (auto* d : both) d->sync(t);
    for (auto* d : both) {
      const devices::X2Reading& m = d->read(can::Clock::time_point::min(), t);
      d->set_torque({-2 * m.qd[0], -2 * m.qd[1], -2 * m.qd[2], -2 * m.qd[3]});
    }
    for (auto* d : both) d->write(t);
    devices::X2Event e;
    for (auto* d : both)
      while (d->pop_event(e)) {
      }
  }
  state.counters["x_realtime"] =
      benchmark::Counter(c.control_period, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_LockstepDyadTick)->Unit(benchmark::kMicrosecond)->MinTime(2.0)->UseRealTime();

// The two plants alone (what the CANopen stack adds is the difference to the above).
void BM_PlantsOnly(benchmark::State& state) {
  sim::SimDyadConfig c = sim::SimDyadConfig::defaults(EXODYAD_SOURCE_DIR "/hw/x2.urdf");
  sim::SimulatedExo a(c.plant[0], c.users[0]), b(c.plant[1], c.users[1]);
  const sim::Vec4 u = sim::Vec4::Zero();
  for (auto _ : state) {
    a.step(u);
    b.step(u);
  }
  state.counters["x_realtime"] =
      benchmark::Counter(c.control_period, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_PlantsOnly)->Unit(benchmark::kMicrosecond)->MinTime(2.0)->UseRealTime();

}  // namespace
