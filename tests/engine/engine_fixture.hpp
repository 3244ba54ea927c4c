#pragma once
// The engine against the simulated dyad, stepped clock, C++-configured (no Lua).
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <sstream>
#include <string>

#include "backends/simulated_backend.hpp"
#include "engine/engine.hpp"
#include "engine/engine_tester.hpp"
#include "log/session_writer.hpp"
#include "sim/sim_dyad.hpp"

namespace exodyad::engine::testing {

inline DyadConfig sim_config() {
  return backends::simulated_dyad_defaults(EXODYAD_SOURCE_DIR "/hw/x2.urdf");
}

inline backends::SimulatorSettings simulator(std::uint64_t seed = 1) {
  backends::SimulatorSettings s;
  s.seed = seed;
  return s;
}

// A joint-space bidirectional coupling with the same gains on every joint (SI).
inline coupling::CouplingSettings joint_coupling(
    double k, double c, coupling::Direction d = coupling::Direction::Bidirectional) {
  coupling::CouplingSettings s;
  s.space = coupling::Space::Joint;
  s.direction = d;
  s.gains.joint.K.setConstant(k);
  s.gains.joint.C.setConstant(c);
  return s;
}

// The engine on the simulated backend; the test keeps the backend's pointer (its way to the
// simulator: fault injection, ground truth).
struct Rig {
  explicit Rig(const DyadConfig& config, log::SessionWriter* writer = nullptr,
               TickProbe* probe = nullptr, const backends::SimulatorSettings& sim = simulator()) {
    EngineOptions o;
    o.writer = writer;
    o.out = &out;
    o.probe = probe;
    auto b = backends::make_simulated_backend(config, sim);
    backend = b.get();
    engine = Engine::create(config, std::move(b), std::move(o));
  }
  // Start-up, then torque on (and the drives in Operation Enabled).
  void start(bool enable = true) {
    const StartupResult r = engine->start_up();
    ASSERT_TRUE(r.ok) << r.message << "\n" << out.str();
    if (!enable) return;
    ASSERT_TRUE(engine->enable_torque());
    engine->run_ticks(20);
    ASSERT_TRUE(engine->snapshot().torque_enabled);
  }
  sim::SimDyad& dyad() { return *backend->dyad(); }

  std::ostringstream out;
  backends::SimulatedBackend* backend = nullptr;  // owned by the engine
  std::unique_ptr<Engine> engine;
};

}  // namespace exodyad::engine::testing
