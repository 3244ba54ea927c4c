#pragma once
// Real CAN interfaces (SocketCAN) as the engine's bus backend: the lab's X2s.
#include <memory>

#include "engine/bus_backend.hpp"
#include "engine/dyad_config.hpp"

namespace exodyad::backends {

// What real exos need of a configuration beyond DyadConfig::validate(): an interface per
// channel, none "simulated", none shared, and DyadConfig::validate_for_real_exos(). Throws
// std::invalid_argument in validate()'s form.
void validate_real_exos(const engine::DyadConfig& dyad);

// The interfaces the configuration names, opened by BusBackend::open() (where a missing
// interface or a controller at another bit rate is refused). Throws as validate_real_exos().
std::unique_ptr<engine::BusBackend> make_socketcan_backend(const engine::DyadConfig& dyad);

}  // namespace exodyad::backends
