#pragma once
// The built-in simulated dyad's own settings (the hardware description's `simulator` table):
// the simulated users and plants, the seed. They configure the simulated backend, never the
// engine, which cannot tell the simulator from real exos.
#include <array>
#include <cstdint>
#include <filesystem>
#include <string_view>

#include "engine/dyad_config.hpp"
#include "sim/simulated_exo.hpp"
#include "sim/user_profile.hpp"

namespace exodyad::backends {

using engine::kExos;

// The interface name that puts an exo's channel on the built-in simulated dyad.
inline constexpr std::string_view kSimulatedInterface = "simulated";

struct SimulatorSettings {
  std::array<sim::UserProfile, kExos> users{sim::paper_user_a(), sim::paper_user_b()};
  // The plants: the simulated exos' own parameters (plant[i].exo, exo_mass_scale: the model
  // error the controller does not know), friction, sensors (noise, offsets), initial walker
  // phase. plant[i].urdf empty = DyadConfig::urdf. control_period and seed are set by the
  // backend (from rate_hz and `seed`).
  std::array<sim::SimulatedExoConfig, kExos> plant = default_plants();
  std::uint64_t seed = 1;  // all of the simulator's randomness; same seed, same session
  // true (default): the users stand still during start-up (the strain gauges are zeroed
  // unloaded) and start walking when start-up is done; false: plant[i].walking as given.
  bool stand_during_startup = true;

  static std::array<sim::SimulatedExoConfig, kExos> default_plants();
};

// What the simulated dyad needs of a configuration beyond DyadConfig::validate(): every
// interface "simulated", valid users and plants. Throws std::invalid_argument in validate()'s
// form ("dyad: exo A: can_interface: ...", "dyad: simulator: users[1]: ...").
void validate_simulated(const engine::DyadConfig& dyad, const SimulatorSettings& simulator);

// What hw/sim-dyad.lua says of the dyad: the defaults with every interface "simulated" (the
// simulator's settings are SimulatorSettings' defaults: the paper's users A and B).
engine::DyadConfig simulated_dyad_defaults(const std::filesystem::path& urdf = "hw/x2.urdf");

}  // namespace exodyad::backends
