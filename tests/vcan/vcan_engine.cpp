// The engine process of the vcan fault tests: the whole engine (real-time clock) on two SocketCAN
// interfaces, configured in C++ as hw/vcan-dyad.lua describes them (each IMU on its exo's
// channel, at 100 Hz), against `exodyad sim --period 10` in another process. It starts up,
// enables torque, ramps the hard joint coupling in, prints "running at ..." (coupled or not, the
// level and the faults) and then keeps the loop running until it is killed (the test SIGKILLs
// it: the drives must stop by themselves).
//   vcan_engine BUS_A BUS_B URDF HEARTBEAT_CONSUMER_MS
// Exit 1 when start-up or enabling fails (the reason on stderr), 2 for usage.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <thread>

#include "backends/socketcan_backend.hpp"
#include "engine/engine.hpp"

namespace {
constexpr double kRateHz = 100.0;
}  // namespace

int main(int argc, char** argv) {
  using namespace exodyad;
  if (argc != 5) {
    std::fprintf(stderr, "usage: vcan_engine BUS_A BUS_B URDF HEARTBEAT_CONSUMER_MS\n");
    return 2;
  }
  const int consumer_ms = std::atoi(argv[4]);
  if (consumer_ms <= 0 || consumer_ms > 60000) {
    std::fprintf(stderr, "vcan_engine: HEARTBEAT_CONSUMER_MS must be 1..60000, got '%s'\n",
                 argv[4]);
    return 2;
  }
  engine::DyadConfig c;
  c.urdf = argv[3];
  // The guest has two channels, so each IMU shares its exo's: the X2's layout then carries
  // 95 % of 1 Mbit/s at 333 Hz (the engine's worst-case estimate, above its 80 % ceiling), and
  // 30 % at 100 Hz, a rate the emulated guest also keeps up with. The drives' heartbeat
  // consumer, what the SIGKILL test is about, does not depend on the rate. `exodyad sim
  // --period 10` matches it.
  c.rate_hz = kRateHz;
  for (int i = 0; i < engine::kExos; ++i) {
    c.exo[i].hw.can_interface = argv[1 + i];
    c.exo[i].hw.imu_interface = argv[1 + i];
    c.exo[i].hw.imu.separate_channel = false;
    // The guest is emulated (no KVM) and shares two busy cores: the sim answers late, PDOs miss
    // their tick and ticks overrun. Only those tolerances are widened; the heartbeat times
    // under test stay the X2's.
    c.exo[i].hw.startup.switch_on_timeout_ms = 5000;
    c.exo[i].hw.startup.transition_timeout_ms = 1000;
    c.exo[i].hw.max_missing_cycles = 50;
    // Both heartbeat consumers (the drives' on the engine, configured into them at start-up,
    // and the engine's on the nodes) as the test says: the guest can stall for more than the
    // X2's 150 ms.
    c.exo[i].hw.heartbeat.drive_consumer_ms = static_cast<std::uint16_t>(consumer_ms);
    c.exo[i].hw.heartbeat.master_consumer_ms = static_cast<std::uint16_t>(consumer_ms);
  }
  c.supervisor.max_overruns = 31;
  c.realtime.priority = 0;
  c.realtime.lock_memory = false;  // a test guest rarely grants it; the engine says so
  // The widened tolerances lie beyond what real exos keep; here they are the test's point, named
  // as a description would name them.
  for (const engine::DyadConfig::Exceeded& x : c.exceeded_real_exo_bounds())
    c.safety_overrides.push_back({x.key, "the emulated vcan guest stalls longer than an X2's bus"});
  std::unique_ptr<engine::BusBackend> backend;
  try {
    c.validate();
    backend = backends::make_socketcan_backend(c);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "vcan_engine: %s\n", e.what());
    return 2;
  }
  engine::EngineOptions o;
  o.clock = engine::ClockKind::kRealTime;
  o.out = &std::cout;
  auto engine = engine::Engine::create(c, std::move(backend), std::move(o));
  const auto r = engine->start_up();
  std::cout << std::flush;
  if (!r.ok) {
    std::fprintf(stderr, "vcan_engine: start-up failed: %s\n", r.message.c_str());
    return 1;
  }
  const auto wait_for = [&](auto condition, double timeout) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
    while (std::chrono::steady_clock::now() < until) {
      if (condition(engine->snapshot())) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  };
  if (!engine->enable_torque() ||
      !wait_for([](const engine::Snapshot& s) { return s.torque_enabled; }, 30)) {
    std::fprintf(stderr, "vcan_engine: torque not enabled (faults 0x%x)\n",
                 engine->snapshot().faults);
    return 1;
  }
  // The coupling as far as the guest lets it come: an emulated guest can overrun ticks or miss
  // PDOs, and the supervisor then reacts as it should (drops the coupling or stops an exo, its
  // drives back to Switched On). Either way the drives' heartbeat consumers are what the kill
  // tests, so the line says what the dyad was doing rather than failing.
  coupling::CouplingSettings hard;
  hard.space = coupling::Space::Joint;
  hard.gains.joint.K.setConstant(70);
  hard.gains.joint.C.setConstant(10);
  const bool set = static_cast<bool>(engine->set_coupling(hard));
  const bool coupled =
      set &&
      wait_for(
          [](const engine::Snapshot& s) { return s.exo[0].coupling_k[0] == 70.0 || s.faults != 0; },
          10) &&
      engine->snapshot().faults == 0;
  const engine::Snapshot s = engine->snapshot();
  std::string faults;
  for (int k = 0; k < engine::kFaultKinds; ++k)
    if (s.faults >> k & 1u)
      faults += std::string(faults.empty() ? "" : " ") +
                engine::rule(static_cast<engine::FaultKind>(k)).name;
  std::printf("running at %.3f s: %s, level %d, faults [%s], overruns %llu\n", s.time,
              coupled ? "coupled" : "not coupled", static_cast<int>(s.level), faults.c_str(),
              static_cast<unsigned long long>(s.overruns));
  std::fflush(stdout);
  for (;;) std::this_thread::sleep_for(std::chrono::seconds(1));
}
