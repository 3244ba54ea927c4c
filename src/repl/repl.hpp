#pragma once
// The interactive REPL: a Lua prompt on the script thread next to a running engine,
// with a small vocabulary for the common cases (repl_commands.hpp) and validated, ramped,
// logged parameter changes (repl_params.hpp).
//
// - One thread: the REPL evaluates on the thread that owns the Lua state (the script thread);
//   step() polls the input for at most the time it is given, so the caller decides how the
//   REPL and its other work (the engine's waits) share the thread. Nothing in Lua is locked.
// - Lua as in the standalone interpreter: a bare expression prints its value; input that is
//   incomplete ('<eof>' expected) continues on the '>>' prompt; history in a file.
// - Its own environment: the protocol globals are read-only (strict sandbox), so what a user
//   assigns at the prompt lives in the REPL's table; reads fall through to the REPL's functions
//   (set, coupling, off, help, keys, quit) and then to the sandbox's globals (the protocol API:
//   state(), now(), mark(), joint{}, ...; the libraries).
// - Ctrl-C interrupts the command that runs (commands run on a Lua thread of their own with the
//   REPL's count hook, which also bounds a runaway command) or drops the line being typed; it
//   never touches the engine: the coupling and the supervisor carry on.
// - Changes go to the engine as a whole coupling target (Engine::set_coupling with source repl):
//   the loop logs every changed value in events.csv (param_change, source repl, its time) and
//   the coupling layer ramps to it between ticks; the REPL adds an info event with the line it
//   showed ("repl: hip.K 0 -> 40 Nm/rad (ramp 0.8 s)"), and one for every refusal.
#include <atomic>
#include <functional>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "coupling/settings.hpp"
#include "repl/repl_line_reader.hpp"
#include "script/limits.hpp"

struct lua_State;

namespace exodyad::script {

class EngineHost;
class Sandbox;

struct ReplOptions {
  double max_step = 0.5;     // relative step allowed per change (0.5 = 50 %)
  std::string history_file;  // "" = none (default_history_file() in the CLI)
  int input_fd = 0;
  std::ostream* out = nullptr;  // nullptr: std::cout
  std::string prompt = "> ", continuation_prompt = ">> ";
};

class Repl {
 public:
  // The REPL with its own sandbox (root: the working directory) and the protocol API over
  // `host` (exodyad repl). The host must be started; limits: the hardware's.
  Repl(EngineHost& host, ReplOptions options);
  // The REPL on a running protocol's sandbox (exodyad run --repl): the protocol API is the
  // protocol's own; the limits are the protocol's effective ones. The sandbox must outlive it.
  Repl(EngineHost& host, Sandbox& protocol_sandbox, ReplOptions options);
  ~Repl();
  Repl(const Repl&) = delete;
  Repl& operator=(const Repl&) = delete;

  // Prompts, then polls the input and evaluates until quit, end of input or SIGTERM/SIGHUP.
  void run();
  // One round: waits at most `timeout` s for input, evaluates the lines that completed. False
  // once the session should end (quit, Ctrl-D, SIGTERM or SIGHUP).
  bool step(double timeout);

  // One line as typed (tests and the loop): a command or Lua, or the continuation of either.
  void feed(const std::string& line);
  bool quit_requested() const { return quit_; }

  // The coupling target in force (EngineHost::coupling_target(): the trial's or the REPL's).
  const coupling::CouplingSettings& target() const;

  // ---- what the vocabulary and the Lua functions do (repl.cpp) ----
  void show_help();
  void show_keys();
  void show_state();
  void show_coupling();
  // `set KEY VALUE` with the value as typed: prints the change or (show_refusal) "refused:
  // reason". Returns the reason ("" when applied). Refusals are logged either way.
  std::string set_text(const std::string& key, const std::string& value, bool show_refusal = true);
  // The Lua form; throws ScriptError("", "refused: ...") so a script can pcall it.
  void set_value(const std::string& key, double number, const std::string* word);
  void off();
  void mark(const std::string& label);
  void clear();
  void request_quit() { quit_ = true; }
  std::ostream& out() const;
  std::string coupling_summary() const;

 private:
  struct Lua;  // repl_lua.cpp: the sandbox, the environment, evaluation and printing

  std::string apply(const coupling::CouplingSettings& target, const std::string& shown);
  void refusal(const std::string& what, const std::string& reason, bool show);
  void watch_safety();
  std::string prompt() const;
  std::vector<std::string> completions() const;

  EngineHost& host_;
  ReplOptions options_;
  std::unique_ptr<Lua> lua_;
  std::unique_ptr<LineReader> reader_;
  std::string pending_;  // an unfinished chunk (continuation lines)
  bool quit_ = false, started_ = false;
  bool during_protocol_ = false;  // on a running protocol's sandbox (exodyad run --repl)
  std::uint32_t faults_reported_ = 0;
};

// The REPL's signal flags: SIGINT interrupts (the running command, or the line being typed),
// SIGTERM and SIGHUP end the session cleanly. Installed while a ReplSignals lives.
class ReplSignals {
 public:
  ReplSignals();
  ~ReplSignals();
  ReplSignals(const ReplSignals&) = delete;
  ReplSignals& operator=(const ReplSignals&) = delete;
  static bool take_interrupt();  // true once per Ctrl-C
  static bool interrupt_pending();
  static bool terminate_requested();
};

}  // namespace exodyad::script
