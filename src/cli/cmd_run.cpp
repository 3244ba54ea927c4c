// exodyad run PROTOCOL [--hw FILE] [--fast] [--yes] [--out DIR] [--seed N] [--display-port N]
//                      [--display-bind ADDR] [--display-allow CIDR] [--no-display] [--quiet]
//                      [--repl] [--enable-torque-unattended]
// Runs a protocol on the dyad (script::EngineHost over the engine): the protocol's checks on the
// virtual clock first (nothing moves before they passed), then the session folder, start-up,
// (real exos) the button test and the torque prompt, torque enabled explicitly, the protocol
// with a live status line, the session closed.
// --repl: the REPL shares the Lua thread and the host of steps 4-6.
#include <getopt.h>
#include <unistd.h>

#include <cstdio>
#include <ctime>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "cli/command.hpp"
#include "cli/repl_during_run.hpp"
#include "cli/run_support.hpp"
#include "cli/session_watchdog.hpp"
#include "display/display_server.hpp"
#include "display/reference_trajectory.hpp"
#include "hardware/calibration.hpp"
#include "log/loop_timing.hpp"
#include "model/model.hpp"
#include "script/text.hpp"

namespace exodyad::cli {
namespace {

constexpr const char* kRunUsage =
    "usage: exodyad run PROTOCOL [--hw FILE] [--fast] [--yes] [--out DIR] [--seed N]\n"
    "                   [--display-port N] [--display-bind ADDR] [--display-allow CIDR]\n"
    "                   [--no-display] [--quiet] [--repl] [--enable-torque-unattended]\n"
    "\n"
    "Run a protocol on the dyad: first its checks as 'exodyad check' makes them (a\n"
    "virtual clock, and for real exos also a run on the simulated dyad; nothing\n"
    "moves before they pass), then the session folder, the engine's\n"
    "start-up (bus load, nodes, strain-gauge zeroing), torque enabled, the protocol's\n"
    "trials with a live status line on a terminal (trial, time left, gait state, K,\n"
    "interaction torque RMS, dead-man and e-stop, faults), and the session closed.\n"
    "Prints where the session folder is ('exodyad report DIR' analyses it).\n"
    "\n"
    "On real exos, between the zeroing and the torque: the button test (press and\n"
    "release each handle's e-stop and dead-man switch when asked, 60 s each) and the\n"
    "torque prompt, which only 'yes' typed on the terminal answers ('clear' clears\n"
    "faults, e.g. the button test's e-stop presses; 'abort' ends the run); --yes\n"
    "does not answer it.\n"
    "\n"
    "Ctrl-C (or SIGTERM) ramps the coupling down to transparency, ends the trial and\n"
    "the run cleanly; a second Ctrl-C stops both exoskeletons at once (safe stop).\n"
    "\n"
    "options:\n"
    "  -w, --hw FILE            hardware description (default: the simulated dyad,\n"
    "                           hw/sim-dyad.lua of the installation)\n"
    "  -f, --fast               stepped clock: as fast as the computer goes (the\n"
    "                           simulated dyad only; serves no feedback page, its\n"
    "                           time would not be the wall clock's)\n"
    "  -y, --yes                answer every prompt automatically (logged); without it\n"
    "                           prompts are asked on the terminal, or are errors when\n"
    "                           stdin is not one\n"
    "  -o, --out DIR            the session folder (default sessions/<date>_<protocol>/)\n"
    "  -s, --seed N             seed of the simulated dyad (default: the description's)\n"
    "      --display-port N     port of the visual feedback page (default 8088, 0: any)\n"
    "      --display-bind ADDR  IPv4 address it listens on (default 127.0.0.1)\n"
    "      --display-allow CIDR remote clients allowed besides loopback (repeatable)\n"
    "      --no-display         serve no page (a simulated user still sees the path)\n"
    "  -q, --quiet              no status line (there is one on a terminal only)\n"
    "      --repl               the interactive Lua prompt of 'exodyad repl' while the\n"
    "                           protocol runs (same commands; no status line; quit\n"
    "                           ends the run as Ctrl-C does; needs --yes if the\n"
    "                           protocol has prompts)\n"
    "      --enable-torque-unattended\n"
    "                           real exos: no button test, no torque prompt, torque\n"
    "                           enabled after the zeroing (a bench test with nobody in\n"
    "                           the exos); without it a run on real exos needs a\n"
    "                           terminal\n"
    "  -h, --help               show this help and exit\n"
    "\n"
    "exit status: 0 completed; 1 environment or hardware failure (start-up, a bus, the\n"
    "session folder, the display, a button not seen in the button test); 2 usage\n"
    "(also real exos without a terminal or --enable-torque-unattended); 3 invalid\n"
    "protocol or hardware description (also a Lua error during a trial, after it was\n"
    "ramped out); 4 stopped by a safety fault; 130 interrupted (Ctrl-C, SIGTERM, or\n"
    "'abort' at a prompt or at the torque prompt).\n";

int usage_error(const std::string& message) {
  std::fprintf(stderr, "exodyad run: %s\n%s", script::printable(message).c_str(), kRunUsage);
  return kExitUsage;
}

struct RunArgs {
  std::string protocol, hw, out;
  bool fast = false, yes = false, quiet = false, no_display = false;
  bool repl = false;        // --repl
  bool unattended = false;  // --enable-torque-unattended
  std::optional<std::uint64_t> seed;
  display::DisplayOptions display;
};

// 0 = parsed; otherwise the exit status.
int parse(int argc, char** argv, RunArgs& a, bool& help) {
  enum { kPort = 1000, kBind, kAllow, kNoDisplay, kRepl, kUnattended };
  static const option kLong[] = {
      {"hw", required_argument, nullptr, 'w'},
      {"fast", no_argument, nullptr, 'f'},
      {"yes", no_argument, nullptr, 'y'},
      {"out", required_argument, nullptr, 'o'},
      {"seed", required_argument, nullptr, 's'},
      {"display-port", required_argument, nullptr, kPort},
      {"display-bind", required_argument, nullptr, kBind},
      {"display-allow", required_argument, nullptr, kAllow},
      {"no-display", no_argument, nullptr, kNoDisplay},
      {"repl", no_argument, nullptr, kRepl},
      {"enable-torque-unattended", no_argument, nullptr, kUnattended},
      {"quiet", no_argument, nullptr, 'q'},
      {"help", no_argument, nullptr, 'h'},
      {nullptr, 0, nullptr, 0},
  };
  int c;
  while ((c = getopt_long(argc, argv, "w:fyo:s:qh", kLong, nullptr)) != -1) {
    switch (c) {
      case 'w':
        a.hw = optarg;
        break;
      case 'f':
        a.fast = true;
        break;
      case 'y':
        a.yes = true;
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
      case kPort: {
        long v = 0;
        if (!parse_int(optarg, 0, 65535, v)) return usage_error("--display-port: 0..65535");
        a.display.port = static_cast<int>(v);
        break;
      }
      case kBind:
        a.display.bind = optarg;
        break;
      case kAllow:
        a.display.allow.emplace_back(optarg);
        break;
      case kNoDisplay:
        a.no_display = true;
        break;
      case kRepl:
        a.repl = true;
        break;
      case kUnattended:
        a.unattended = true;
        break;
      case 'q':
        a.quiet = true;
        break;
      case 'h':
        help = true;
        return 0;
      default:
        std::fputs(kRunUsage, stderr);
        return kExitUsage;
    }
  }
  if (optind >= argc) return usage_error("missing PROTOCOL");
  if (argc - optind > 1) return usage_error("exactly one PROTOCOL expected");
  a.protocol = argv[optind];
  // The page's options are refused here, not when the page starts after the session folder.
  if (const auto why = display::options_problem(a.display)) return usage_error(*why);
  return 0;
}

int exit_status(const script::RunResult& r, const script::EngineHost& host) {
  if (host.torque_declined()) return kExitInterrupted;  // the operator's word, nothing enabled
  if (!host.failure().empty()) return kExitFailure;
  switch (host.stop_reason()) {
    case script::EngineHost::Stop::kInterrupted:
      return kExitInterrupted;
    case script::EngineHost::Stop::kFault:
      return kExitFault;
    case script::EngineHost::Stop::kLogFailure:
      return kExitFailure;
    case script::EngineHost::Stop::kNone:
      break;
  }
  if (r.status == script::RunStatus::Error) return kExitInvalid;
  if (r.status == script::RunStatus::Cancelled) return kExitInterrupted;  // 'abort' at a prompt
  return kExitOk;
}

}  // namespace

int run_run(int argc, char** argv) {
  RunArgs a;
  bool help = false;
  if (const int status = parse(argc, argv, a, help); status != 0) return status;
  if (help) {
    std::fputs(kRunUsage, stdout);
    return kExitOk;
  }
  install_signal_handlers();     // a Ctrl-C from now on is never lost
  SessionWatchdog watchdog({});  // and is answered even if the script thread never comes back

  // 1. The hardware description and the protocol's checks: nothing exists or moves before.
  std::optional<script::HardwareDescription> hw = load_hw_or_report(a.hw);
  if (!hw) return kExitInvalid;
  if (a.fast && !hw->simulated)
    return usage_error("--fast needs the simulated dyad (" + hw->file +
                       " describes real exos, which run in real time)");
  if (a.seed) {
    if (!hw->simulated) return usage_error("--seed needs the simulated dyad");
    hw->simulator.seed = *a.seed;
  }
  if (!a.fast && !real_time_ready_or_report(*hw)) return kExitInvalid;
  const script::PromptMode prompts = script::prompt_mode(a.yes, isatty(STDIN_FILENO) == 1);
  const script::RunResult dry = dry_run(a.protocol, *hw, prompts);
  if (dry.status != script::RunStatus::Completed) {
    report(dry.error.empty() ? "cancelled" : dry.error);
    return kExitInvalid;
  }
  if (a.repl)
    if (const std::string why = ReplDuringRun::refusal(dry, a.yes); !why.empty())
      return usage_error(why);
  if (!hw->simulated) {
    // What check does next, before real exos: the protocol on the simulated dyad, where its
    // callbacks see walking users' angles (the virtual clock's are all 0).
    std::cout << "checking the protocol on the simulated dyad first (as exodyad check)\n"
              << std::flush;
    const int status = simulated_check(a.protocol, *hw, dry_prompts(prompts), dry.timeline);
    if (status == kExitInterrupted || status == kExitFailure) return status;
    if (status != kExitOk) {
      std::fprintf(stderr,
                   "exodyad run: the protocol's run on the simulated dyad failed (above); "
                   "nothing was started\n");
      return kExitInvalid;
    }
  }
  // Torque on real exos is the operator's answer on the terminal: without one, refused after
  // the protocol's checks, before any folder or bus exists.
  if (!hw->simulated && !a.unattended && isatty(STDIN_FILENO) != 1) {
    std::fprintf(stderr,
                 "exodyad run: %s describes real exos: torque is enabled at a prompt on the "
                 "terminal, and stdin is not one (--yes does not answer it); "
                 "--enable-torque-unattended enables it without, for a bench test with nobody "
                 "in the exos\n",
                 script::printable(hw->file).c_str());
    return kExitUsage;
  }
  if (interrupted_early()) return kExitInterrupted;
  // Real exos run only with a calibration of theirs (exodyad calibrate), checked again against
  // the nodes' serials at start-up.
  if (!hw->simulated)
    if (const std::string why = script::calibration_refusal(*hw, std::time(nullptr));
        !why.empty()) {
      std::fprintf(stderr, "exodyad run: %s\n", script::printable(why).c_str());
      return kExitUncalibrated;
    }
  bool feedback = false;
  for (const script::TrialSpec& t : dry.timeline.trials) feedback = feedback || t.feedback;

  // 2. The session folder and the engine (no bus touched yet).
  script::EngineHostOptions o;
  o.clock = a.fast ? engine::ClockKind::kStepped : engine::ClockKind::kRealTime;
  o.session.info.protocol_name = dry.timeline.protocol.name;
  o.session.info.protocol_path = dry.timeline.protocol.file;
  o.session.out_dir = a.out;
  o.input_fd = STDIN_FILENO;
  if (a.unattended && !hw->simulated) o.torque_start = script::TorqueStart::kUnattended;
  // The live status line on a terminal only: a log or a pipe gets the events, not 5 lines a s.
  o.status = !a.quiet && isatty(STDOUT_FILENO) == 1 ? script::EngineHostOptions::Status::kTerminal
                                                    : script::EngineHostOptions::Status::kNone;
  if (a.repl) o.status = script::EngineHostOptions::Status::kNone;  // the prompt's line
  o.planned_trials = static_cast<int>(dry.timeline.trials.size());
  // The page follows the engine's clock: on the stepped clock a trial would flash by, and a
  // port another run holds would fail a run that nobody watches. The simulated user still sees
  // the path (EngineHost's Feedback).
  o.serve_display = feedback && !a.no_display && !a.fast;
  o.display = a.display;
  if (o.serve_display)
    if (const auto why = display::listen_problem(a.display)) {
      report("exodyad run: " + *why);
      return kExitFailure;
    }
  std::unique_ptr<script::EngineHost> host;
  try {
    host = std::make_unique<script::EngineHost>(*hw, std::move(o));
  } catch (const log::LogError& e) {
    report(std::string("exodyad run: ") + e.what());
    return kExitFailure;
  } catch (const script::HostError& e) {  // a bus another process is the master of
    std::fprintf(stderr, "exodyad run: %s\n", e.what());
    return kExitFailure;
  } catch (const std::exception& e) {  // configuration, URDF, reference trajectory
    report(hw->file + ": " + e.what());
    return kExitInvalid;
  }
  // File names and the protocol's name are the user's text: printable() as every such line.
  std::ostringstream header;
  header << "session: " << host->session_dir().string() << "\n"
         << "hardware: " << (hw->file.empty() ? hw->name : hw->file) << " ("
         << (hw->simulated ? "simulated dyad" : "real exos") << ", "
         << (a.fast ? "stepped clock" : "real time") << ")\n"
         << "protocol: " << dry.timeline.protocol.name << ", " << dry.timeline.trials.size()
         << " trials, " << dry.timeline.end << " s; checks passed\n";
  std::cout << script::printable(header.str()) << std::flush;

  // 3. The run: start-up when the protocol first reaches the engine, then its trials.
  script::RunResult r;
  {
    const SignalRoute route(*host);
    const SessionWatchdog::Attachment watched(watchdog, *host);
    script::RunOptions ro;
    ro.prompts = prompts;
    script::EngineHost* h = host.get();
    ro.sandbox.print = [h](std::string_view text) { print_protocol_line(h->now(), text); };
    std::unique_ptr<ReplDuringRun> repl;
    if (a.repl) repl = std::make_unique<ReplDuringRun>(*host, ro, 0.5);
    r = script::run_protocol(a.protocol, *host, ro);
    repl.reset();  // the protocol's sandbox is gone
    if (r.status == script::RunStatus::Error && host->failure().empty()) host->log_error(r.error);
    host->finish();
  }
  const int status = exit_status(r, *host);
  if (!host->failure().empty()) {
    report("exodyad run: " + host->failure());
  } else if (status == kExitInvalid) {
    report(r.error);
  } else if (status != kExitOk) {
    const std::string why = host->stop_message();
    report("exodyad run: " + (why.empty() ? std::string("the operator aborted at a prompt") : why));
  }
  if (const auto& timing = host->loop_timing()) std::cout << log::timing_summary(*timing) << "\n";
  std::cout << "session " << (status == kExitOk ? "complete" : "closed") << ": "
            << script::printable(host->session_dir().string()) << "\n";
  return status;
}

}  // namespace exodyad::cli
