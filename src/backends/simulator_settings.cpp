#include "backends/simulator_settings.hpp"

#include <stdexcept>
#include <string>

#include "backends/interface_names.hpp"

namespace exodyad::backends {

std::array<sim::SimulatedExoConfig, kExos> SimulatorSettings::default_plants() {
  std::array<sim::SimulatedExoConfig, kExos> p{};
  // The paper's users walked unsynchronized without coupling: start B a third of a cycle later.
  p[1].initial_phase = 0.3;
  return p;
}

void validate_simulated(const engine::DyadConfig& dyad, const SimulatorSettings& simulator) {
  check_interface_names(dyad, true);
  // Runs a lower layer's validate() and puts where in front of its message.
  const auto nested = [](const std::string& where, const auto& check) {
    try {
      check();
    } catch (const std::invalid_argument& e) {
      engine::refuse_config(where, e.what());
    }
  };
  for (int i = 0; i < kExos; ++i) {
    const std::string w = "simulator: ";
    nested(w + "users[" + std::to_string(i) + "]", [&] { simulator.users[i].validate(); });
    nested(w + "plant[" + std::to_string(i) + "]", [&] {
      sim::SimulatedExoConfig p = simulator.plant[i];
      if (p.urdf.empty()) p.urdf = dyad.urdf;
      p.control_period = dyad.period();
      p.validate();
    });
  }
}

engine::DyadConfig simulated_dyad_defaults(const std::filesystem::path& urdf) {
  engine::DyadConfig c;
  c.urdf = urdf;
  for (engine::ExoConfig& e : c.exo) {
    e.hw.can_interface = std::string(kSimulatedInterface);
    e.hw.imu_interface = std::string(kSimulatedInterface);
  }
  return c;
}

}  // namespace exodyad::backends
