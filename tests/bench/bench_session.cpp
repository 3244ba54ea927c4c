// A whole session as `exodyad run --fast` runs it: hw/sim-dyad.lua, the protocol on the
// script thread through script::EngineHost, the engine on the stepped clock in lockstep with the
// simulated dyad, the session folder written (trial CSVs, events.csv, session.json, fdatasync at
// each flush). Counters: x_realtime = session (engine) seconds per wall second; rows_per_s = CSV
// rows written per wall second.
//   BM_SessionHardTrial: one 20 s trial of the paper's hard coupling (K 70, C 10) and a 5 s rest.
//   BM_PapersSession: protocols/icorr2023.lua, 808.8 s of session time (prompts answered).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "hardware/hardware.hpp"
#include "host/engine_host.hpp"
#include "script/protocol_runner.hpp"

namespace {

namespace fs = std::filesystem;
using namespace exodyad;

// Runs `protocol` once into a fresh folder; returns the engine's seconds, adds the rows written.
double run_session(const fs::path& protocol, const fs::path& out, double& rows) {
  fs::remove_all(out);
  const script::HardwareDescription hw =
      script::load_hardware(EXODYAD_SOURCE_DIR "/hw/sim-dyad.lua");
  std::ostringstream text;
  script::EngineHostOptions o;
  o.clock = engine::ClockKind::kStepped;
  o.session.info.protocol_name = "bench";
  o.session.out_dir = out;
  o.out = &text;
  script::EngineHost host(hw, std::move(o));
  script::RunOptions ro;
  ro.prompts = script::PromptMode::AssumeYes;
  ro.sandbox.print = [](std::string_view) {};
  const script::RunResult r = script::run_protocol(protocol, host, ro);
  host.finish();
  if (r.status != script::RunStatus::Completed) throw std::runtime_error(r.error);
  rows += static_cast<double>(host.writer().rows_written());
  return host.now();
}

void run_benchmark(benchmark::State& state, const fs::path& protocol) {
  const fs::path out =
      fs::temp_directory_path() / ("exodyad_bench_session_" + std::to_string(::getpid()));
  double session_s = 0, rows = 0;
  try {
    for (auto _ : state) session_s += run_session(protocol, out, rows);
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
  }
  fs::remove_all(out);
  state.counters["x_realtime"] = benchmark::Counter(session_s, benchmark::Counter::kIsRate);
  state.counters["rows_per_s"] = benchmark::Counter(rows, benchmark::Counter::kIsRate);
}

void BM_SessionHardTrial(benchmark::State& state) {
  const fs::path protocol =
      fs::temp_directory_path() / ("exodyad_bench_hard_" + std::to_string(::getpid()) + ".lua");
  std::ofstream(protocol)
      << "protocol{ name = 'bench' }\n"
         "trial{ name = 'hard', duration = 20, coupling = joint{ K = 70, C = 10 } }\n"
         "rest(5)\n";
  run_benchmark(state, protocol);
  fs::remove(protocol);
}
BENCHMARK(BM_SessionHardTrial)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(2);

void BM_PapersSession(benchmark::State& state) {
  run_benchmark(state, EXODYAD_SOURCE_DIR "/protocols/icorr2023.lua");
}
BENCHMARK(BM_PapersSession)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

}  // namespace
