// The engine's whole tick for both exos (SYNC, PDO collection and decoding, estimation, coupling,
// WECC with the default active-set solver, supervision, RPDOs, log rows, snapshot) in lockstep
// with the simulated dyad, with the paper's hard joint coupling (K = 70 Nm/rad, C = 10 Nm s/rad)
// active. Counters: per-tick median and p99 of the whole tick, and of the engine's own part
// (the whole tick minus SYNC's send, during which the lockstep simulator steps both plants and
// answers with its PDOs); x_realtime = simulated seconds per wall second.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <sstream>
#include <vector>

#include "backends/simulated_backend.hpp"
#include "engine/engine.hpp"

namespace {

using namespace exodyad;

double percentile(std::vector<double>& v, double p) {
  if (v.empty()) return 0;
  const auto k = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

void BM_EngineTickLockstep(benchmark::State& state) {
  engine::DyadConfig c = backends::simulated_dyad_defaults(EXODYAD_SOURCE_DIR "/hw/x2.urdf");
  std::ostringstream out;
  engine::EngineOptions o;
  o.out = &out;
  auto e = engine::Engine::create(c, backends::make_simulated_backend(c), std::move(o));
  if (!e->start_up().ok || !e->enable_torque()) {
    state.SkipWithError("start-up failed");
    return;
  }
  coupling::CouplingSettings hard;
  hard.space = coupling::Space::Joint;
  hard.gains.joint.K.setConstant(70);
  hard.gains.joint.C.setConstant(10);
  e->run_ticks(20);
  if (!e->set_coupling(hard)) state.SkipWithError("coupling refused");
  e->run_ticks(700);  // ramped in (K: 70 / 50 per s = 1.4 s)

  std::vector<double> whole, own;
  whole.reserve(1 << 20);
  own.reserve(1 << 20);
  for (auto _ : state) {
    e->run_ticks(1);
    const engine::Snapshot& s = e->snapshot();
    whole.push_back(s.tick_us);
    own.push_back(s.tick_us - s.sync_us);
  }
  state.counters["tick_p50_us"] = percentile(whole, 0.5);
  state.counters["tick_p99_us"] = percentile(whole, 0.99);
  state.counters["engine_p50_us"] = percentile(own, 0.5);
  state.counters["engine_p99_us"] = percentile(own, 0.99);
  state.counters["faults"] = static_cast<double>(e->snapshot().faults);
  state.counters["x_realtime"] =
      benchmark::Counter(c.period(), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_EngineTickLockstep)->Unit(benchmark::kMicrosecond)->MinTime(3.0)->UseRealTime();

}  // namespace
