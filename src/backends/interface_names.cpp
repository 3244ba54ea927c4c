#include "backends/interface_names.hpp"

#include <set>
#include <string>
#include <utility>

#include "backends/simulator_settings.hpp"

namespace exodyad::backends {

void check_interface_names(const engine::DyadConfig& dyad, bool simulated) {
  std::set<std::string> interfaces;
  for (const engine::ExoConfig& e : dyad.exo) {
    const bool imu_channel = e.hw.imu.present && e.hw.imu.separate_channel;
    const std::pair<const char*, const std::string*> channels[] = {
        {"can_interface", &e.hw.can_interface}, {"imu_interface", &e.hw.imu_interface}};
    for (int c = 0; c < (imu_channel ? 2 : 1); ++c) {
      const std::string& name = *channels[c].second;
      const std::string f = "exo " + e.hw.name + ": " + channels[c].first;
      if (name.empty()) engine::refuse_config(f, "must name a CAN interface (or \"simulated\")");
      const bool sim_name = name == kSimulatedInterface;
      if (simulated && !sim_name)
        engine::refuse_config(
            f,
            "the dyad is simulated, so every interface must be \"simulated\" (got '" + name + "')");
      if (!simulated && sim_name)
        engine::refuse_config(
            f,
            "\"simulated\" needs the whole dyad simulated (simulated = true); a dyad of one "
            "real and one simulated exo is not supported");
      if (!sim_name && !interfaces.insert(name).second)
        engine::refuse_config(
            f, "interface '" + name +
                   "' is used twice; every channel needs its own interface (two masters on one "
                   "bus would read each other's frames)");
    }
  }
}

}  // namespace exodyad::backends
