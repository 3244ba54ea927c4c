#pragma once
// Internal to the backends: the check of the channels' interface names, which only the backend
// can judge ("simulated" is the simulated dyad's name, SocketCAN needs one interface per
// channel).
#include "engine/dyad_config.hpp"

namespace exodyad::backends {

// simulated: every name must be "simulated"; else none may be, none may be empty and no two
// channels may share an interface. Throws std::invalid_argument (engine::refuse_config).
void check_interface_names(const engine::DyadConfig& dyad, bool simulated);

}  // namespace exodyad::backends
