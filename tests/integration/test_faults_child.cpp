// The engine process of the signal tests (test_faults_signals.cpp): the whole engine against the
// in-process simulated dyad with a session folder, a coupled trial, and what the program does on
// SIGTERM (as `exodyad run` does: ramp the coupling down, stop both exos, end the trial, close
// the log, exit 0).
//   test_faults_child OUT_DIR stepped|realtime URDF
// Prints "coupled" once the hard coupling is ramped in (then it waits for the signal), and
// "stopped" after the orderly end. Exit 0 when the log closed cleanly, 1 otherwise, 2 for usage.
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <thread>

#include "backends/simulated_backend.hpp"
#include "engine/engine.hpp"
#include "log/session_writer.hpp"

namespace {

using namespace exodyad;

std::atomic<engine::Engine*> g_engine{nullptr};
volatile sig_atomic_t g_terminated = 0;

void on_sigterm(int) {
  // Async-signal-safe: atomic stores only (Engine::request_abort and cancel are).
  if (engine::Engine* e = g_engine.load()) {
    e->request_abort();
    e->cancel();
  }
  g_terminated = 1;
}

void say(const char* line) {
  std::printf("%s\n", line);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4 ||
      (std::strcmp(argv[2], "stepped") != 0 && std::strcmp(argv[2], "realtime") != 0)) {
    std::fprintf(stderr, "usage: test_faults_child OUT_DIR stepped|realtime URDF\n");
    return 2;
  }
  const bool stepped = std::strcmp(argv[2], "stepped") == 0;
  engine::DyadConfig config = backends::simulated_dyad_defaults(argv[3]);
  config.realtime.priority = 0;  // whatever the host grants: not the point here
  // A loaded 2-core machine overruns now and then: not the fault under test here.
  config.supervisor.max_overruns = 31;
  config.supervisor.overrun_window = 0.1;
  config.realtime.lock_memory = false;

  log::SessionConfig sc;
  sc.info.protocol_name = "sigterm";
  sc.info.protocol_source = "-- the signal test's engine process";
  sc.info.rate_hz = config.rate_hz;
  sc.out_dir = argv[1];
  sc.sync_on_flush = false;
  auto writer = log::SessionWriter::create(sc);

  engine::EngineOptions o;
  o.clock = stepped ? engine::ClockKind::kStepped : engine::ClockKind::kRealTime;
  o.writer = writer.get();
  auto engine =
      engine::Engine::create(config, backends::make_simulated_backend(config), std::move(o));

  struct sigaction sa {};
  sa.sa_handler = on_sigterm;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGTERM, &sa, nullptr);
  g_engine.store(engine.get());

  const auto advance = [&](double seconds) {
    if (stepped)
      engine->run_ticks(static_cast<std::uint64_t>(seconds * config.rate_hz) + 1);
    else
      std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  };
  const auto wait_for = [&](auto condition, double timeout) {
    for (double waited = 0; waited < timeout; waited += 0.01) {
      if (condition(engine->snapshot())) return true;
      advance(0.01);
    }
    return condition(engine->snapshot());
  };

  if (const auto r = engine->start_up(); !r.ok) {
    std::fprintf(stderr, "start-up failed: %s\n", r.message.c_str());
    return 1;
  }
  if (!engine->enable_torque() ||
      !wait_for([](const engine::Snapshot& s) { return s.torque_enabled; }, 2)) {
    std::fprintf(stderr, "torque not enabled\n");
    return 1;
  }
  log::TrialInfo trial;
  trial.index = 1;
  trial.name = "sigterm";
  writer->begin_trial(trial);
  coupling::CouplingSettings hard;
  hard.space = coupling::Space::Joint;
  hard.gains.joint.K.setConstant(70);
  hard.gains.joint.C.setConstant(10);
  if (!engine->begin_trial(1, "sigterm", hard) ||
      !wait_for([](const engine::Snapshot& s) { return s.exo[0].coupling_k[0] == 70.0; }, 5)) {
    std::fprintf(stderr, "the coupling did not ramp in\n");
    return 1;
  }
  say("coupled");

  // Walk coupled until the signal (stepped: at most 10 min of simulated time).
  for (double t = 0; !g_terminated && t < 600; t += 0.01) advance(0.01);
  if (!g_terminated) return 1;

  // The orderly end: the abort ramps the coupling down, then stops both exos.
  const bool stopped = wait_for(
      [](const engine::Snapshot& s) {
        return !s.aborting && s.exo[0].torque == engine::TorqueState::kStopped &&
               s.exo[1].torque == engine::TorqueState::kStopped;
      },
      config.supervisor.abort_ramp_timeout + 1);
  (void)engine->end_trial();
  (void)engine->wait_idle(2);
  if (stepped)
    engine->run_ticks(5);
  else
    engine->stop();
  g_engine.store(nullptr);
  const bool closed = writer->close();
  say(stopped ? "stopped" : "not stopped");
  return stopped && closed ? 0 : 1;
}
