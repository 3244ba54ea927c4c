// exodyad repl [--hw FILE] [--out DIR] [--seed N] [--max-step X] [--history FILE]
// The interactive REPL: the engine on the dyad (the simulated one by default) on the
// real-time clock, and a Lua prompt on this (the script) thread with the REPL's vocabulary
// (repl/repl.hpp). The session folder records everything as a run does; with no trial open,
// the rows go to idle.csv and every change to events.csv.
#include <getopt.h>
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <string>
#include <thread>

#include "cli/command.hpp"
#include "cli/repl_during_run.hpp"
#include "cli/run_support.hpp"
#include "cli/session_watchdog.hpp"
#include "repl/repl.hpp"
#include "repl/repl_commands.hpp"
#include "repl/repl_line_reader.hpp"
#include "repl/repl_params.hpp"

namespace exodyad::cli {
namespace {

constexpr const char* kReplUsageHead =
    "usage: exodyad repl [--hw FILE] [--out DIR] [--seed N] [--max-step X]\n"
    "                    [--history FILE]\n"
    "\n"
    "Start the engine on the dyad (the simulated one by default) on the real-time\n"
    "clock, torque enabled and no coupling, and an interactive Lua prompt to watch\n"
    "and change the coupling while the users walk. Every change is checked against\n"
    "the same limits as a protocol's trial and against the step rule, shown as\n"
    "'old -> new (ramp N s)', ramped in by the coupling layer between ticks and\n"
    "written to the session's events.csv (param_change, source repl, with its time);\n"
    "a refusal says why and is logged too. The rows go to idle.csv of the session\n"
    "folder (no trial is open).\n"
    "\n"
    "'exodyad run PROTOCOL --repl' offers the same prompt while a protocol runs:\n"
    "there set changes the running trial's coupling only (between trials the\n"
    "protocol holds transparency), within the protocol's limits; the trial's end\n"
    "ramps it out; quit ends the run as Ctrl-C does without --repl.\n"
    "\n"
    "commands at the prompt:\n";

constexpr const char* kReplUsageTail =
    "\n"
    "Lua at the prompt, as in the standalone interpreter: a bare expression prints\n"
    "its value; unfinished input continues on the '>>' prompt; variables assigned\n"
    "there live in the REPL's own table (the protocol functions - state(), now(),\n"
    "mark(), joint{}, ... - and the libraries are read-only). Tab completes\n"
    "commands, keys and names. Ctrl-C interrupts the running command or drops the\n"
    "line being typed; it never changes the coupling or the safety of the users.\n"
    "Ctrl-D, quit or SIGTERM end the session cleanly: the coupling ramps out, torque\n"
    "off, the log is closed.\n"
    "\n"
    "options:\n"
    "  -w, --hw FILE        hardware description (default: the simulated dyad,\n"
    "                       hw/sim-dyad.lua of the installation)\n"
    "  -o, --out DIR        the session folder (default sessions/<date>_repl/)\n"
    "  -s, --seed N         seed of the simulated dyad (default: the description's)\n"
    "  -m, --max-step X     largest relative change of one value per 'set' (default\n"
    "                       0.5 = 50 % of the value applied now, which follows the\n"
    "                       last change at the coupling's ramp rates, or of its limit\n"
    "                       when that is 0); more is refused\n"
    "      --history FILE   history file (default: $EXODYAD_HISTORY, else\n"
    "                       ~/.exodyad_history; an empty EXODYAD_HISTORY keeps none)\n"
    "  -h, --help           show this help and exit\n"
    "\n"
    "exit status: 0 the session ended and its log is complete; 1 environment or\n"
    "hardware failure (start-up, the session folder, the log); 2 usage; 3 invalid\n"
    "hardware description.\n";

void print_usage(std::FILE* out) {
  std::fputs(kReplUsageHead, out);
  std::fputs(script::command_help_text().c_str(), out);
  std::fputs("\nkeys of set (therapists' units, as in joint{} and task{}):\n", out);
  for (const std::string& k : script::param_key_help()) std::fprintf(out, "  %s\n", k.c_str());
  std::fputs(kReplUsageTail, out);
}

int usage_error(const std::string& message) {
  std::fprintf(stderr, "exodyad repl: %s\n", message.c_str());
  print_usage(stderr);
  return kExitUsage;
}

struct ReplArgs {
  std::string hw, out, history;
  bool history_given = false;
  std::optional<std::uint64_t> seed;
  double max_step = 0.5;
};

int parse(int argc, char** argv, ReplArgs& a, bool& help) {
  enum { kHistory = 1000 };
  static const option kLong[] = {
      {"hw", required_argument, nullptr, 'w'},
      {"out", required_argument, nullptr, 'o'},
      {"seed", required_argument, nullptr, 's'},
      {"max-step", required_argument, nullptr, 'm'},
      {"history", required_argument, nullptr, kHistory},
      {"help", no_argument, nullptr, 'h'},
      {nullptr, 0, nullptr, 0},
  };
  int c;
  while ((c = getopt_long(argc, argv, "w:o:s:m:h", kLong, nullptr)) != -1) {
    switch (c) {
      case 'w':
        a.hw = optarg;
        break;
      case 'o':
        a.out = optarg;
        break;
      case 's': {
        std::uint64_t v = 0;
        if (!parse_u64(optarg, v)) return usage_error("--seed: not a non-negative integer");
        a.seed = v;
        break;
      }
      case 'm': {
        const std::optional<double> v = script::parse_number(optarg);
        if (!v || !(*v > 0) || *v > 10)
          return usage_error("--max-step: a relative step above 0 and at most 10 (0.5 = 50 %)");
        a.max_step = *v;
        break;
      }
      case kHistory:
        a.history = optarg;
        a.history_given = true;
        break;
      case 'h':
        help = true;
        return 0;
      default:
        print_usage(stderr);
        return kExitUsage;
    }
  }
  if (optind < argc) return usage_error(std::string("unexpected argument '") + argv[optind] + "'");
  return 0;
}

}  // namespace

int run_repl(int argc, char** argv) {
  ReplArgs a;
  bool help = false;
  if (const int status = parse(argc, argv, a, help); status != 0) return status;
  if (help) {
    print_usage(stdout);
    return kExitOk;
  }
  install_signal_handlers();     // a Ctrl-C during start-up is not lost (the REPL takes over after)
  SessionWatchdog watchdog({});  // and is answered even if a REPL command never comes back

  std::optional<script::HardwareDescription> hw = load_hw_or_report(a.hw);
  if (!hw || !real_time_ready_or_report(*hw)) return kExitInvalid;
  if (!hw->simulated && isatty(STDIN_FILENO) != 1) {
    std::fprintf(stderr,
                 "exodyad repl: %s describes real exos: torque is enabled at a prompt on the "
                 "terminal, and stdin is not one\n",
                 hw->file.c_str());
    return kExitUsage;
  }
  if (a.seed) {
    if (!hw->simulated) return usage_error("--seed needs the simulated dyad");
    hw->simulator.seed = *a.seed;
  }
  script::EngineHostOptions o;
  o.clock = engine::ClockKind::kRealTime;
  o.session.info.protocol_name = "repl";
  o.session.out_dir = a.out;
  o.input_fd = STDIN_FILENO;
  std::unique_ptr<script::EngineHost> host;
  try {
    host = std::make_unique<script::EngineHost>(*hw, std::move(o));
  } catch (const log::LogError& e) {
    std::fprintf(stderr, "exodyad repl: %s\n", e.what());
    return kExitFailure;
  } catch (const script::HostError& e) {  // a bus another process is the master of
    std::fprintf(stderr, "exodyad repl: %s\n", e.what());
    return kExitFailure;
  } catch (const std::exception& e) {  // configuration, URDF
    std::fprintf(stderr, "%s: %s\n", hw->file.c_str(), e.what());
    return kExitInvalid;
  }
  std::cout << "session: " << host->session_dir().string() << "\n"
            << "hardware: " << (hw->file.empty() ? hw->name : hw->file) << " ("
            << (hw->simulated ? "simulated dyad" : "real exos") << ", real time)\n"
            << std::flush;
  try {
    host->start();
  } catch (const script::HostError& e) {
    std::fprintf(stderr, "exodyad repl: %s\n", e.what());
    host->finish();
    return host->torque_declined() ? kExitInterrupted : kExitFailure;
  }
  if (interrupted_early()) {
    host->finish();
    return kExitInterrupted;
  }
  std::cout << "torque enabled, coupling none. 'help' lists the commands, 'quit' ends.\n"
            << std::flush;
  {
    const script::ReplSignals signals;
    const SessionWatchdog::Attachment watched(watchdog, *host);
    script::ReplOptions ro;
    ro.max_step = a.max_step;
    ro.history_file = a.history_given ? a.history : script::default_history_file();
    ro.input_fd = STDIN_FILENO;
    script::Repl repl(*host, ro);
    repl.run();
  }
  const bool log_ok = host->finish();
  std::cout << "session " << (log_ok ? "complete" : "closed, the log failed") << ": "
            << host->session_dir().string() << "\n";
  return log_ok ? kExitOk : kExitFailure;
}

// ---- exodyad run --repl ---------------------------------------------------------------------

ReplDuringRun::ReplDuringRun(script::EngineHost& host, script::RunOptions& run_options,
                             double max_step)
    : host_(host), max_step_(max_step) {
  run_options.on_sandbox = [this](script::Sandbox& sandbox) {
    script::ReplOptions ro;
    ro.max_step = max_step_;
    ro.history_file = script::default_history_file();
    ro.input_fd = STDIN_FILENO;
    signals_ = std::make_unique<script::ReplSignals>();  // over the run's own handlers
    repl_ = std::make_unique<script::Repl>(host_, sandbox, ro);
    host_.set_wait_hook([this](double seconds) { wait(seconds); });
    std::cout << "repl: 'help' lists the commands; 'quit' ends the run (ramped out)\n"
              << std::flush;
  };
}

ReplDuringRun::~ReplDuringRun() {
  host_.set_wait_hook(nullptr);
  repl_.reset();
  signals_.reset();
}

void ReplDuringRun::wait(double seconds) {
  if (!ended_ && repl_ && !repl_->step(seconds)) {
    ended_ = true;
    host_.interrupt(false);  // as a first Ctrl-C: the trial ramps out, the run ends
  } else if (ended_ && seconds > 0) {
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  }
}

std::string ReplDuringRun::refusal(const script::RunResult& dry_run, bool yes) {
  if (yes) return "";
  int prompts = 0;
  for (const script::TimelineEntry& e : dry_run.timeline.entries)
    prompts += e.kind == script::TimelineEntry::Kind::Prompt ? 1 : 0;
  if (prompts == 0) return "";
  return "--repl: the protocol asks " + std::to_string(prompts) +
         " prompt(s) and the REPL owns the terminal; add --yes to answer them automatically";
}

}  // namespace exodyad::cli
