#include "backends/simulated_backend.hpp"

#include <cstdio>
#include <exception>

namespace exodyad::backends {

// The simulated nodes' time source is the engine's clock: their timers (heartbeats, the drives'
// consumer of the master's heartbeat) run on the time the engine ticks with, stepped or real.
class SimulatedBackend::EngineTime final : public canopen::TimeSource {
 public:
  explicit EngineTime(const engine::EngineClock& clock) : clock_(clock) {}
  canopen::Time now() const override { return clock_.now(); }

 private:
  const engine::EngineClock& clock_;
};

SimulatedBackend::SimulatedBackend(const engine::DyadConfig& dyad,
                                   const SimulatorSettings& simulator)
    : stand_(simulator.stand_during_startup) {
  validate_simulated(dyad, simulator);
  for (int i = 0; i < kExos; ++i) {
    const engine::ExoConfig& e = dyad.exo[i];
    config_.hw[i] = e.hw;
    config_.users[i] = simulator.users[i];
    config_.plant[i] = simulator.plant[i];
    if (config_.plant[i].urdf.empty()) config_.plant[i].urdf = dyad.urdf;
    if (stand_) config_.plant[i].walking = false;
    walking_[i] = simulator.plant[i].walking;
    names_[i] = e.hw.name;
    bitrate_[i] = e.bitrate;
    separate_imu_[i] = e.hw.imu.present && e.hw.imu.separate_channel;
  }
  config_.seed = simulator.seed;
  config_.control_period = dyad.period();
}

SimulatedBackend::~SimulatedBackend() {
  // The engine's endpoints go first, then the dyad (its sink endpoints), then the buses.
  for (auto& ep : main_ep_) ep.reset();
  for (auto& ep : imu_ep_) ep.reset();
  dyad_.reset();
}

std::string SimulatedBackend::open(const engine::EngineClock& clock) {
  try {
    time_ = std::make_unique<EngineTime>(clock);
    for (int i = 0; i < kExos; ++i) {
      main_bus_[i] = std::make_unique<can::VirtualBus>("sim-" + names_[i], bitrate_[i]);
      if (separate_imu_[i])
        imu_bus_[i] = std::make_unique<can::VirtualBus>("sim-" + names_[i] + "-imu", bitrate_[i]);
    }
    dyad_ = sim::SimDyad::lockstep(
        config_,
        {{{main_bus_[0].get(), imu_bus_[0].get()}, {main_bus_[1].get(), imu_bus_[1].get()}}},
        *time_);
    for (int i = 0; i < kExos; ++i) {
      main_ep_[i] = main_bus_[i]->open();
      if (imu_bus_[i]) imu_ep_[i] = imu_bus_[i]->open();
    }
  } catch (const std::exception& e) {
    return std::string("simulated dyad: ") + e.what();
  }
  return {};
}

std::string SimulatedBackend::describe() const {
  char b[96];
  std::snprintf(b, sizeof b, "simulated dyad (lockstep on in-process buses, seed %llu)",
                static_cast<unsigned long long>(config_.seed));
  return b;
}

void SimulatedBackend::started_up() {
  if (!stand_) return;
  for (int i = 0; i < kExos; ++i) dyad_->exo(i).walker().set_walking(walking_[i]);
}

}  // namespace exodyad::backends
