#pragma once
// The built-in simulated dyad as the engine's bus backend. Each exo gets its own in-process
// VirtualBus per channel; the simulated X2 nodes are sink endpoints on them, in lockstep: every
// answer to a SYNC is queued before the engine's send returns, and the plants advance one
// control period per SYNC. The caller keeps a pointer to the backend it handed to the engine:
// that is its way to the simulator (the visual reference for the simulated users, fault
// injection and ground truth in the tests), never through the engine.
#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "backends/simulator_settings.hpp"
#include "can/virtual_bus.hpp"
#include "engine/bus_backend.hpp"
#include "engine/dyad_config.hpp"
#include "sim/sim_dyad.hpp"

namespace exodyad::backends {

class SimulatedBackend final : public engine::BusBackend {
 public:
  // Throws std::invalid_argument (validate_simulated) for a configuration the simulated dyad
  // cannot run; the plants' models are loaded by open().
  SimulatedBackend(const engine::DyadConfig& dyad, const SimulatorSettings& simulator);
  ~SimulatedBackend() override;

  std::string open(const engine::EngineClock& clock) override;
  std::string describe() const override;
  can::Bus& main(int exo) override { return *main_ep_[exo]; }
  can::Bus* imu(int exo) override { return imu_ep_[exo].get(); }
  bool lockstep() const override { return true; }
  void started_up() override;

  // The simulator behind the buses, nullptr before open(). Its SimulatedExo's mailbox is how a
  // displayed reference reaches a simulated user (SimulatedExo::show_visual_reference).
  sim::SimDyad* dyad() { return dyad_.get(); }

 private:
  class EngineTime;

  sim::SimDyadConfig config_;
  std::array<std::string, kExos> names_;
  std::array<std::uint32_t, kExos> bitrate_{};
  std::array<bool, kExos> separate_imu_{};
  bool stand_ = true;
  std::array<bool, kExos> walking_{};
  std::unique_ptr<EngineTime> time_;
  std::array<std::unique_ptr<can::VirtualBus>, kExos> main_bus_, imu_bus_;
  std::unique_ptr<sim::SimDyad> dyad_;
  std::array<std::unique_ptr<can::VirtualBus::Endpoint>, kExos> main_ep_, imu_ep_;
};

inline std::unique_ptr<SimulatedBackend> make_simulated_backend(
    const engine::DyadConfig& dyad, const SimulatorSettings& simulator = {}) {
  return std::make_unique<SimulatedBackend>(dyad, simulator);
}

}  // namespace exodyad::backends
