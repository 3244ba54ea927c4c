#pragma once
// exodyad run PROTOCOL --repl: the REPL on the protocol's own sandbox, on the script
// thread, read while the protocol waits (EngineHost::set_wait_hook): no second thread touches
// Lua. `quit`, Ctrl-D or SIGTERM at the prompt end the run as a first Ctrl-C does without the
// REPL (the trial ramps out, exit status 130); Ctrl-C at the prompt follows the REPL's rule (it
// drops the line or interrupts the REPL's command, never the run).
#include <memory>
#include <string>

#include "host/engine_host.hpp"
#include "repl/repl.hpp"
#include "script/protocol_runner.hpp"

namespace exodyad::cli {

class ReplDuringRun {
 public:
  // Sets run_options.on_sandbox: the REPL starts when the protocol's sandbox exists.
  ReplDuringRun(script::EngineHost& host, script::RunOptions& run_options, double max_step);
  // The wait hook removed, the terminal back to normal, the history saved. Destroy it as soon
  // as run_protocol() returned (its sandbox is gone).
  ~ReplDuringRun();
  ReplDuringRun(const ReplDuringRun&) = delete;
  ReplDuringRun& operator=(const ReplDuringRun&) = delete;

  // Why --repl cannot run this protocol ("" if it can): the REPL owns the terminal, so a
  // protocol's prompts must be answered automatically (--yes).
  static std::string refusal(const script::RunResult& dry_run, bool yes);

 private:
  void wait(double seconds);

  script::EngineHost& host_;
  double max_step_;
  std::unique_ptr<script::ReplSignals> signals_;
  std::unique_ptr<script::Repl> repl_;
  bool ended_ = false;
};

}  // namespace exodyad::cli
