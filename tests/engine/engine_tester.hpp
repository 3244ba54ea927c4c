#pragma once
// The tests' way into an Engine's parts that are no business of its users: the devices (what
// the master believes of each drive) and the engine's own end of a bus (fault injection: a
// bus-off the master sees).
#include "can/bus.hpp"
#include "devices/x2_device.hpp"
#include "engine/engine.hpp"

namespace exodyad::engine {

class EngineTester {
 public:
  static const devices::X2Device& device(const Engine& engine, int exo) {
    return *engine.devices_[exo];
  }
  static can::Bus& main_bus(Engine& engine, int exo) { return engine.backend_->main(exo); }
};

}  // namespace exodyad::engine
