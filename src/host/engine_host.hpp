#pragma once
// The ProtocolHost over the real-time engine: what `exodyad run` (and the REPL, on the same Lua
// thread and host) drives. It owns the session folder (log::SessionWriter) and the engine; every
// call comes from the script thread. What the operator sees and answers (the status line, the
// prompts) is drawn and read by its OperatorTerminal (operator_terminal.hpp).
//
// Clocks: stepped (--fast, the simulated dyad only): wait_until runs the engine's ticks in the
// script thread, deterministic, as fast as they compute; real time: the engine's loop thread
// ticks on its own clock and wait_until sleeps until the engine's time has reached t.
//
// Order of a run (cmd_run.cpp):
//   EngineHost host(hw, options);          // session folder, engine created (no bus touched)
//   run_protocol(file, host, ...);         // begin_protocol: limits tightened, then start():
//                                          //   start-up, (real exos) the button test and the
//                                          //   torque prompt, torque enabled explicitly
//   host.finish();                         // an open trial ramped out, torque off, log closed
// Nothing moves before begin_protocol(), which the protocol reaches only after it passed its dry
// run (the caller runs it on a VirtualHost first).
//
// Visual feedback: for a trial with feedback = {...}, the recorded reference
// (HardwareDescription::feedback_reference) is scaled once per trial (make_display_reference),
// shown by the display server (started in start() when options.serve_display) and, on the
// simulated dyad, given to the simulated user who sees it (sim::Walker::set_visual_reference,
// applied on the thread that runs the ticks).
//
// Signals: interrupt() is async-signal-safe. The first cancels (the trial's coupling ramps down
// to transparency, the trial and the run end cleanly); the second requests the engine's
// immediate safe stop (level 3).
#include <atomic>
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "display/display_server.hpp"
#include "engine/engine.hpp"
#include "hardware/hardware.hpp"
#include "host/operator_terminal.hpp"
#include "log/lock_file.hpp"
#include "log/session_writer.hpp"
#include "script/protocol_host.hpp"

namespace exodyad::script {

// The engine or its buses failed (start-up, a node that does not answer, the display cannot
// listen): an environment failure, not a fault of the protocol.
class HostError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Where the master's lock on a CAN interface lives: /run/lock/exodyad-<interface>.lock, or under
// /tmp where /run/lock cannot be written. Every EngineHost on real exos holds one per interface
// of the dyad, so two processes are never masters on the same bus (the simulated dyad's slave,
// `exodyad sim`, takes none).
std::filesystem::path bus_lock_path(std::string_view interface);

// One lock per interface of a real dyad (none for the simulated one), taken before anything
// else exists: a second master is refused before it creates a session folder or opens a
// socket. Throws HostError naming the interface and the process that holds it.
std::vector<std::unique_ptr<log::LockFile>> lock_buses(const HardwareDescription& hw);

// How start() enables the torque after start-up and the strain-gauge zeroing.
enum class TorqueStart : std::uint8_t {
  kDirect,  // at once (the simulated dyad: nobody is inside)
  // The button test (each handle's e-stop and dead-man switch seen pressed and released), then
  // the torque prompt, which only the operator's 'yes' answers (real exos).
  kAsk,
  kUnattended,  // at once, logged as unattended (a bench test with nobody in the exos)
};

struct EngineHostOptions {
  engine::ClockKind clock = engine::ClockKind::kStepped;
  // The session folder (out_dir or sessions_root) and its description; the host fills in the
  // hardware, the users, the rate and the software version.
  log::SessionConfig session;
  std::ostream* out = nullptr;  // start-up lines, prompts, the status line; nullptr: std::cout
  int input_fd = 0;             // where the operator's answers to prompts are read
  // The live status line: none, one updating line (a terminal), or a line every status_period s
  // of wall time.
  using Status = StatusMode;
  Status status = Status::kNone;
  double status_period = 5.0;
  int planned_trials = 0;  // for "trial 3/7" (0: unknown)
  // The visual feedback page: started at start() when true (a trial of the protocol has
  // feedback and --no-display was not given).
  bool serve_display = false;
  display::DisplayOptions display;
  double ramp_timeout = 30;  // s of engine time a trial's ramp-out may take at most
  // Default: kDirect on the simulated dyad, kAsk on real exos.
  std::optional<TorqueStart> torque_start;
  double button_test_timeout = 60;     // s of engine time for each button's press and release
  engine::TickProbe* probe = nullptr;  // the engine's fault-injection hooks (tests)
};

class EngineHost final : public ProtocolHost {
 public:
  // Takes the buses' locks (real exos), creates the session folder and the engine. Throws
  // HostError (a bus another process is the master of), log::LogError (folder),
  // std::invalid_argument or model::ModelError (configuration), display::ReferenceError (the
  // reference trajectory file).
  EngineHost(const HardwareDescription& hw, EngineHostOptions options);
  ~EngineHost() override;

  // Start-up (bus load, nodes, zeroing), the loop thread in real time, the display, torque
  // enabled explicitly. begin_protocol() calls it after tightening the limits; the REPL calls it
  // itself. Throws HostError. Idempotent.
  void start();
  bool started() const { return started_; }
  // Ends the session: an open trial ramps out, torque off (real time: the loop thread ends
  // after its orderly ramp-down), the display stops, the log is closed. Idempotent; false if
  // the log failed.
  bool finish();

  // Ctrl-C / SIGTERM, from a signal handler (async-signal-safe): the first cancels (the trial
  // ramps out, the run ends), a second one with `escalate` (Ctrl-C, not SIGTERM) requests the
  // immediate safe stop.
  void interrupt(bool escalate = true) noexcept;
  int interrupts() const noexcept { return interrupts_.load(); }

  // ---- the watchdog's view (cli/session_watchdog.hpp) ----
  // The script thread passes through the host (waits, prompt polls, commands, REPL rounds):
  // script::note_script_alive(). After abandon() the thread is parked here instead.
  void pulse() noexcept;
  bool finishing() const noexcept { return finishing_.load(); }  // finish() was entered
  // From another thread, when the script thread is stuck outside the host: the session closes
  // without it (real time: the loop's orderly ramp-out and stop of both exos, then the loop
  // ends; the display stops; `why` is logged; the log is closed). Nothing of the host may be
  // used afterwards except session_dir(); the caller then exits the process.
  void abandon(const std::string& why);

  // Why the run ended early, for the exit status.
  enum class Stop : std::uint8_t { kNone, kInterrupted, kFault, kLogFailure };
  Stop stop_reason() const;
  // The environment failure start() threw (HostError), "" if none: the run's exit status 1,
  // unless torque_declined().
  const std::string& failure() const { return failure_; }
  // start() ended at the button test or the torque prompt on the operator's word ('abort', end
  // of input, Ctrl-C): nothing was enabled; failure() says where.
  bool torque_declined() const { return torque_declined_; }
  std::string stop_message() const;  // "fault: heartbeat_lost (exo B)", "" if none
  // The loop's timing as finish() recorded it in session.json; nullopt before.
  const std::optional<log::LoopTiming>& loop_timing() const { return loop_timing_; }

  // An error of the protocol, written into events.csv (an Info event "error: ...").
  void log_error(const std::string& message);

  // ---- the REPL, on the script thread ----
  // Called by wait_until in place of its sleep (real time: with the s it may take) or after
  // each stretch of ticks (stepped: with 0), so the REPL reads its input while a protocol
  // waits. Empty: sleep.
  void set_wait_hook(std::function<void(double seconds)> hook) { wait_hook_ = std::move(hook); }
  // The coupling target the host last gave the engine: the open trial's, none between trials,
  // or what set_coupling() set.
  const coupling::CouplingSettings& coupling_target() const { return coupling_target_; }
  // A trial is open (begin_trial() ran, end_trial() not yet).
  bool trial_open() const { return trial_open_; }
  // A new coupling target from the REPL or the operator (validated by the caller against
  // effective_limits()); the engine logs each changed value with `source`.
  engine::CommandResult set_coupling(const coupling::CouplingSettings& target,
                                     log::ParamSource source);
  // The operator's recovery (exodyad-safety(7), RECOVERY): the engine's clear_faults, refused
  // while a condition behind a fault holds. Waits until the loop applied or refused it; the
  // engine logs either in events.csv. message: what was cleared, or the refusal's reason.
  struct ClearResult {
    bool cleared = false;
    std::string message;
  };
  ClearResult clear_faults();
  // The limits in force: the protocol's effective ones once begin_protocol() ran, else the
  // hardware's.
  const SafetyLimits& effective_limits() const {
    return protocol_limits_ ? *protocol_limits_ : hw_.limits;
  }

  engine::Engine& engine() { return *engine_; }
  const engine::Engine& engine() const { return *engine_; }
  log::SessionWriter& writer() { return *writer_; }
  const std::filesystem::path& session_dir() const { return writer_->directory(); }
  std::string display_url() const;  // "" when the page is not served
  // The status line now (without the terminal's control characters).
  std::string status_line() const;

  // ---- ProtocolHost ----
  const SafetyLimits& hardware_limits() const override { return hw_.limits; }
  void begin_protocol(const ProtocolInfo& info, const SafetyLimits& limits) override;
  double now() const override { return engine_->now(); }
  void wait_until(double t) override;
  void begin_trial(const TrialSpec& trial) override;
  void end_trial(TrialEnd how) override;
  void begin_rest(double duration) override;
  std::optional<std::string> prompt(const std::string& text, bool wait_for_operator) override;
  void mark(const std::string& label) override;
  LiveState live_state() const override;
  std::uint64_t heel_strikes_of_a() const override { return engine_->heel_strikes_of_a(); }
  bool cancelled() const override;
  // Recorded in session.json (log::SessionWriter::record_include).
  void included(const std::string& file, const std::string& text) override {
    writer_->record_include(file, text);
  }

  class Feedback;  // engine_host_display.cpp

 private:
  void bring_up();
  // operator_start.cpp: what stands between start-up and torque on real exos.
  void button_test();
  void test_button(int exo, bool estop);
  void ask_to_enable_torque();
  [[noreturn]] void decline(const std::string& why);
  bool operator_present();  // the script thread's wait: no Ctrl-C, the log alive
  void drain_commands(double timeout);
  void push(const char* what, const std::function<engine::CommandResult()>& command,
            const std::string& where);
  void log_event(log::EventKind kind, const std::string& text);
  void tick_or_sleep(double seconds);
  void show_status(bool force);
  void end_status_line();
  std::ostream& out() const;

  HardwareDescription hw_;
  EngineHostOptions options_;
  OperatorTerminal terminal_;  // the status line and the prompts' answers (after options_)
  std::vector<std::unique_ptr<log::LockFile>> bus_locks_;  // released after the engine
  std::unique_ptr<log::SessionWriter> writer_;             // outlives the engine (declared first)
  std::unique_ptr<Feedback> feedback_;  // display source, the simulated user's displayed path
  std::unique_ptr<engine::Engine> engine_;
  std::unique_ptr<display::DisplayServer> display_;
  bool started_ = false, finished_ = false, log_ok_ = true;
  bool trial_open_ = false, torque_declined_ = false;
  int trial_index_ = 0;
  double trial_duration_ = 0;
  std::string trial_name_;
  std::string failure_;
  std::atomic<int> interrupts_{0};
  std::atomic<bool> finishing_{false}, abandoned_{false};
  // The REPL's view.
  std::function<void(double)> wait_hook_;
  coupling::CouplingSettings coupling_target_;
  std::optional<SafetyLimits> protocol_limits_;
  std::optional<log::LoopTiming> loop_timing_;
};

}  // namespace exodyad::script
