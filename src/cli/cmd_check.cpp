// exodyad check PROTOCOL [--hw FILE] [--yes]: runs a protocol on the virtual clock without
// waiting (script::VirtualHost) and prints its timeline, then runs it against the simulated dyad
// in stepped mode (script::EngineHost, a temporary session folder) and prints the peak commanded
// interaction and motor torques per user and trial; `file:line: reason` and exit status 3 on
// any error of the protocol or the hardware description, 4 if the simulated run faulted.
#include <getopt.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "cli/command.hpp"
#include "cli/run_support.hpp"
#include "hardware/hardware.hpp"
#include "host/engine_host.hpp"
#include "log/csv.hpp"
#include "script/protocol_runner.hpp"
#include "script/text.hpp"
#include "script/virtual_host.hpp"

namespace exodyad::cli {
namespace {

constexpr const char* kCheckUsage =
    "usage: exodyad check PROTOCOL [--hw FILE] [--yes] [--no-sim]\n"
    "\n"
    "Load a protocol and run it on a virtual clock without waiting, with the same\n"
    "checks as 'exodyad run' (units, ranges, the hardware's limits, the sandbox),\n"
    "and print its timeline: each trial with its start, duration and coupling in\n"
    "therapists' units, rests, prompts, marks, and the effective limits. Then run it\n"
    "against the simulated dyad on a stepped clock (no waiting; a lab description's\n"
    "limits and controller settings on simulated exos) and print the peak commanded\n"
    "interaction and motor torques per user and trial. Nothing real moves. On the\n"
    "first error print 'file:line: reason' and exit with status 3.\n"
    "\n"
    "options:\n"
    "  -w, --hw FILE  hardware description whose limits the protocol may only\n"
    "                 tighten (default: the simulated dyad, hw/sim-dyad.lua)\n"
    "  -y, --yes      answer every prompt automatically; without it a prompt is\n"
    "                 an error unless stdin is a terminal (as for 'exodyad run')\n"
    "  -n, --no-sim   the static checks and the timeline only (no simulated run)\n"
    "  -h, --help     show this help and exit\n"
    "\n"
    "exit status: 0 the protocol is valid; 1 the simulated dyad could not start; 2\n"
    "usage; 3 invalid protocol or hardware description; 4 the simulated run was\n"
    "stopped by a safety fault.\n";

int usage_error(const std::string& message) {
  std::fprintf(stderr, "exodyad check: %s\n%s", message.c_str(), kCheckUsage);
  return kExitUsage;
}

// Peaks of one user in one trial (Nm, over the joints and the trial's ticks).
struct Peaks {
  double tau_int = 0;  // |desired interaction torque| the coupling commanded
  double motor = 0;    // |motor torque| WECC commanded
  void add(const Peaks& p) {
    tau_int = std::max(tau_int, p.tau_int);
    motor = std::max(motor, p.motor);
  }
};

// From the trial's CSV as the session folder holds it: what was commanded, tick by tick.
bool trial_peaks(const std::filesystem::path& file, std::array<Peaks, 2>& out, std::string& error) {
  std::ifstream in(file);
  std::string line;
  if (!std::getline(in, line)) {
    error = file.string() + ": empty";
    return false;
  }
  auto parser = log::TickRowParser::from_header(line, error);
  if (!parser) return false;
  log::TickRow row;
  while (std::getline(in, line)) {
    if (!parser->parse(line, row, error)) return false;
    Peaks& p = out[row.exo == 0 ? 0 : 1];
    for (double v : row.tau_int_desired) p.tau_int = std::max(p.tau_int, std::abs(v));
    for (double v : row.tau_motor) p.motor = std::max(p.motor, std::abs(v));
  }
  return true;
}

std::string cell(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%9.1f", v);
  return b;
}

// The protocol against the simulated dyad, stepped clock, into a temporary session folder.
int simulated_run(const std::string& protocol, const script::HardwareDescription& hw,
                  script::PromptMode prompts, const script::Timeline& timeline) {
  char pattern[] = "/tmp/exodyad-check-XXXXXX";
  if (::mkdtemp(pattern) == nullptr) {
    std::perror("exodyad check: mkdtemp");
    return kExitFailure;
  }
  const std::filesystem::path tmp = pattern;
  struct Cleanup {
    std::filesystem::path dir;
    ~Cleanup() {
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    }
  } cleanup{tmp};

  const script::HardwareDescription sim = script::simulated_variant(hw);
  std::ostringstream startup;
  script::EngineHostOptions o;
  o.clock = engine::ClockKind::kStepped;
  o.session.info.protocol_name = timeline.protocol.name;
  o.session.info.protocol_path = timeline.protocol.file;
  o.session.out_dir = tmp / "session";
  o.session.sync_on_flush = false;
  o.out = &startup;
  o.planned_trials = static_cast<int>(timeline.trials.size());
  std::unique_ptr<script::EngineHost> host;
  try {
    host = std::make_unique<script::EngineHost>(sim, std::move(o));
  } catch (const std::exception& e) {
    report(hw.file + ": " + e.what());
    return kExitInvalid;
  }
  const auto wall0 = std::chrono::steady_clock::now();
  script::RunResult r;
  {
    const SignalRoute route(*host);
    script::RunOptions ro;
    ro.prompts = prompts;
    ro.sandbox.print = [](std::string_view) {};
    r = script::run_protocol(protocol, *host, ro);
    if (r.status == script::RunStatus::Error && host->failure().empty()) host->log_error(r.error);
    host->finish();
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (!host->failure().empty()) {
    report("exodyad check: simulated dyad: " + host->failure() + "\n" + startup.str());
    return kExitFailure;
  }
  if (host->stop_reason() == script::EngineHost::Stop::kInterrupted) return kExitInterrupted;
  if (r.status == script::RunStatus::Error) {
    report(r.error);
    return kExitInvalid;
  }
  if (host->stop_reason() != script::EngineHost::Stop::kNone) {
    report("exodyad check: simulated run: " + host->stop_message());
    return kExitFault;
  }

  const log::SessionFile session = log::read_session_json(host->session_dir() / "session.json");
  std::printf(
      "\nsimulated run (stepped clock, seed %llu): %zu trial%s, %.1f s simulated in "
      "%.1f s\n",
      static_cast<unsigned long long>(sim.simulator.seed), session.trials.size(),
      session.trials.size() == 1 ? "" : "s", host->now(), wall);
  std::printf(
      "peak commanded torques, Nm (|desired interaction torque| the coupling asked, "
      "|motor torque| WECC commanded; any joint):\n");
  std::printf("  %-24s %9s %9s %9s %9s\n", "trial", "A tau_int", "A motor", "B tau_int", "B motor");
  std::array<Peaks, 2> all{};
  for (const log::TrialRecord& t : session.trials) {
    std::array<Peaks, 2> p{};
    std::string error;
    if (!trial_peaks(host->session_dir() / t.file, p, error)) {
      std::fprintf(stderr, "exodyad check: simulated run: %s\n", error.c_str());
      return kExitFailure;
    }
    all[0].add(p[0]);
    all[1].add(p[1]);
    std::printf("  %-24s %s %s %s %s\n", t.info.name.c_str(), cell(p[0].tau_int).c_str(),
                cell(p[0].motor).c_str(), cell(p[1].tau_int).c_str(), cell(p[1].motor).c_str());
  }
  if (std::filesystem::exists(host->session_dir() / "idle.csv")) {
    std::array<Peaks, 2> p{};
    std::string error;
    if (trial_peaks(host->session_dir() / "idle.csv", p, error)) {
      all[0].add(p[0]);
      all[1].add(p[1]);
      std::printf("  %-24s %s %s %s %s\n", "(between trials)", cell(p[0].tau_int).c_str(),
                  cell(p[0].motor).c_str(), cell(p[1].tau_int).c_str(), cell(p[1].motor).c_str());
    }
  }
  std::printf("  %-24s %s %s %s %s\n", "whole protocol", cell(all[0].tau_int).c_str(),
              cell(all[0].motor).c_str(), cell(all[1].tau_int).c_str(), cell(all[1].motor).c_str());
  return kExitOk;
}

}  // namespace

int simulated_check(const std::string& protocol, const script::HardwareDescription& hw,
                    script::PromptMode prompts, const script::Timeline& timeline) {
  return simulated_run(protocol, hw, prompts, timeline);
}

int run_check(int argc, char** argv) {
  static const option kLong[] = {
      {"hw", required_argument, nullptr, 'w'},
      {"yes", no_argument, nullptr, 'y'},
      {"no-sim", no_argument, nullptr, 'n'},
      {"help", no_argument, nullptr, 'h'},
      {nullptr, 0, nullptr, 0},
  };
  std::string hw_file;
  bool yes = false, no_sim = false;
  int c;
  while ((c = getopt_long(argc, argv, "w:ynh", kLong, nullptr)) != -1) {
    switch (c) {
      case 'w':
        hw_file = optarg;
        break;
      case 'y':
        yes = true;
        break;
      case 'n':
        no_sim = true;
        break;
      case 'h':
        std::fputs(kCheckUsage, stdout);
        return kExitOk;
      default:
        std::fputs(kCheckUsage, stderr);
        return kExitUsage;
    }
  }
  if (optind >= argc) return usage_error("missing PROTOCOL");
  if (argc - optind > 1) return usage_error("exactly one PROTOCOL expected");
  const std::string protocol = argv[optind];

  const std::optional<script::HardwareDescription> hw = load_hw_or_report(hw_file);
  if (!hw) return kExitInvalid;
  script::VirtualHost::Options vo;
  vo.limits = hw->limits;
  script::VirtualHost host(vo);
  script::RunOptions options;
  options.prompts = script::prompt_mode(yes, isatty(STDIN_FILENO) == 1);
  // check never asks: an interactive run would, so the prompt is answered here.
  if (options.prompts == script::PromptMode::Ask) options.prompts = script::PromptMode::AssumeYes;
  options.sandbox.print = [&host](std::string_view text) { print_protocol_line(host.now(), text); };
  const script::RunResult r = script::run_protocol(protocol, host, options);
  if (r.status != script::RunStatus::Completed) {
    report(r.error.empty() ? "cancelled" : r.error);
    return kExitInvalid;
  }
  std::cout << script::printable("hardware: " + hw->file + " (" + hw->name + ")") << "\n";
  for (const engine::SafetyOverride& o : hw->dyad.safety_overrides)
    std::cout << script::printable("safety override: " + o.key + ": " + o.reason) << "\n";
  script::print_timeline(r.timeline, std::cout);
  std::cout << std::flush;
  if (no_sim) return kExitOk;
  return simulated_run(protocol, *hw, options.prompts, r.timeline);
}

}  // namespace exodyad::cli
