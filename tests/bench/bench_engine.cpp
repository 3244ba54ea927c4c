// The engine's whole tick for both exos (SYNC, PDO collection and decoding, estimation, coupling,
// WECC with the default active-set solver, supervision, RPDOs, log rows, snapshot) in lockstep
// with the simulated dyad, with the paper's hard joint coupling (K = 70 Nm/rad, C = 10 Nm s/rad)
// active. Counters: per-tick median and p99 of the whole tick, and of the engine's own part
// (the whole tick minus SYNC's send, during which the lockstep simulator steps both plants and
// answers with its PDOs); x_realtime = simulated seconds per wall second.
//
// BM_EngineLoopRealTime: the same dyad on the real-time clock, its own loop thread paced by
// CLOCK_MONOTONIC, each iteration one second of the loop; the argument is the SCHED_FIFO
// priority asked for (0: SCHED_OTHER, memory not locked). Counters: the loop's timing record
// (the session folder's loop_timing) over the whole run: tick start lateness and tick time
// quantiles (upper edges of 1/25-decade bins), overruns, skipped periods, what was granted.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <memory>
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

// An engine on the simulated dyad, started up with torque on; nullptr (and the benchmark
// skipped) when start-up fails.
std::unique_ptr<engine::Engine> started_engine(const engine::DyadConfig& c, engine::EngineOptions o,
                                               benchmark::State& state) {
  auto e = engine::Engine::create(c, backends::make_simulated_backend(c), std::move(o));
  if (!e->start_up().ok || !e->enable_torque()) {
    state.SkipWithError("start-up failed");
    return nullptr;
  }
  return e;
}

coupling::CouplingSettings hard_joint_coupling() {
  coupling::CouplingSettings hard;
  hard.space = coupling::Space::Joint;
  hard.gains.joint.K.setConstant(70);
  hard.gains.joint.C.setConstant(10);
  return hard;
}

void BM_EngineTickLockstep(benchmark::State& state) {
  engine::DyadConfig c = backends::simulated_dyad_defaults(EXODYAD_SOURCE_DIR "/hw/x2.urdf");
  std::ostringstream out;
  engine::EngineOptions o;
  o.out = &out;
  auto e = started_engine(c, std::move(o), state);
  if (!e) return;
  const coupling::CouplingSettings hard = hard_joint_coupling();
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

void BM_EngineLoopRealTime(benchmark::State& state) {
  engine::DyadConfig c = backends::simulated_dyad_defaults(EXODYAD_SOURCE_DIR "/hw/x2.urdf");
  c.realtime.priority = static_cast<int>(state.range(0));
  c.realtime.lock_memory = state.range(0) > 0;
  for (engine::ExoConfig& x : c.exo) x.hw.strain_zeroing_time = 0.2;
  // Measured, not judged: the supervisor's overrun fault would end the loop's coupling early.
  c.supervisor.max_overruns = 31;
  std::ostringstream out;
  engine::EngineOptions o;
  o.clock = engine::ClockKind::kRealTime;
  o.out = &out;
  auto e = started_engine(c, std::move(o), state);
  if (!e) return;
  const coupling::CouplingSettings hard = hard_joint_coupling();
  e->wait_until(e->now() + 0.1);
  if (!e->set_coupling(hard)) state.SkipWithError("coupling refused");
  e->wait_until(e->now() + 1.5);  // ramped in
  for (auto _ : state) e->wait_until(e->now() + 1.0);
  const std::uint64_t faults = e->snapshot().faults;
  e->stop();
  const log::LoopTiming t = e->loop_timing();
  state.counters["lateness_p50_us"] = t.lateness->p50_us;
  state.counters["lateness_p99_us"] = t.lateness->p99_us;
  state.counters["lateness_p999_us"] = t.lateness->p999_us;
  state.counters["lateness_max_us"] = t.lateness->max_us;
  state.counters["tick_p50_us"] = t.compute.p50_us;
  state.counters["tick_p99_us"] = t.compute.p99_us;
  state.counters["tick_max_us"] = t.compute.max_us;
  state.counters["overruns"] = static_cast<double>(t.overruns);
  state.counters["skipped"] = static_cast<double>(t.skipped_periods);
  state.counters["fifo"] = t.sched_fifo ? 1 : 0;
  state.counters["locked"] = t.memory_locked ? 1 : 0;
  state.counters["faults"] = static_cast<double>(faults);
  state.SetLabel(t.real_time);
}
BENCHMARK(BM_EngineLoopRealTime)
    ->ArgName("fifo_priority")
    ->Arg(80)
    ->Arg(0)
    ->Iterations(10)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
