#pragma once
// Runs a protocol: the file's chunk as a Lua coroutine on the script thread; its blocking calls
// (trial, rest, prompt, wait_cycles) yield to the scheduler here, which carries them out through
// a ProtocolHost and resumes the coroutine. A Lua error in a trial's each= callback ends the trial
// through the host (the coupling ramps down) and the run with that error.
//
// Nothing moves before a protocol has passed its checks: run_checked() runs it to completion on
// a VirtualHost (virtual clock, the host's limits) first and only then on the real host.
#include <filesystem>
#include <functional>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "script/protocol_host.hpp"
#include "script/sandbox.hpp"
#include "script/schema.hpp"

namespace exodyad::script {

enum class PromptMode : std::uint8_t {
  Ask,        // interactive: the host asks the operator
  AssumeYes,  // --yes: every prompt is answered automatically (and logged)
  Refuse,     // non-interactive without --yes: a prompt() is an error at its line
};
// The rule `run` and `check` share: --yes answers; otherwise a terminal on stdin asks; otherwise
// prompts are errors.
PromptMode prompt_mode(bool yes, bool interactive);

struct RunOptions {
  PromptMode prompts = PromptMode::Refuse;
  SandboxOptions sandbox;     // its `interrupted` is replaced by the host's cancelled()
  double poll_period = 0.01;  // s between checks of wait_cycles()
  // Called once the protocol's sandbox exists, before its chunk runs (the REPL of `exodyad run
  // --repl` shares it). The sandbox ends when run_protocol() returns.
  std::function<void(Sandbox&)> on_sandbox;
};

struct TimelineEntry {
  enum class Kind : std::uint8_t { Trial, Rest, Prompt, Mark, WaitCycles };
  Kind kind = Kind::Mark;
  double start = 0;     // s, host clock
  double duration = 0;  // s
  std::string text;     // prompt text, mark label, "2 cycles"
  int trial = 0;        // index into Timeline::trials + 1 (Trial entries)
  TrialEnd end = TrialEnd::Completed;
  std::string where;  // file:line of the call
};

struct Timeline {
  ProtocolInfo protocol;
  SafetyLimits limits;  // effective (hardware tightened by the protocol)
  SafetyLimits hardware;
  std::vector<TrialSpec> trials;
  std::vector<TimelineEntry> entries;
  double end = 0;  // s, host clock when the run ended
};

enum class RunStatus : std::uint8_t { Completed, Error, Cancelled };

struct RunResult {
  RunStatus status = RunStatus::Completed;
  std::string error;     // "file:line: reason" when status == Error
  bool dry_run = false;  // the result is the dry run's: nothing reached the real host
  Timeline timeline;
};

// Runs `file` against `host`. Never throws for problems of the protocol: they are the result.
RunResult run_protocol(const std::filesystem::path& file, ProtocolHost& host,
                       const RunOptions& options = {});

// The dry run on a VirtualHost with host.hardware_limits() (prompts answered automatically unless
// options.prompts is Refuse, print() silent), then, only if it completed, the run on `host`.
RunResult run_checked(const std::filesystem::path& file, ProtocolHost& host,
                      const RunOptions& options = {});

// The timeline as `exodyad check` prints it (therapists' units).
void print_timeline(const Timeline& timeline, std::ostream& out);

// The protocol language, for the man page and its drift test.
struct FunctionDoc {
  std::string name;       // "trial"
  std::string signature;  // "trial{ name=, duration=, ... }"
  std::string doc;        // one line
  bool blocking;          // yields to the scheduler
};
std::vector<FunctionDoc> protocol_functions();
std::vector<FieldDoc> protocol_fields();  // protocol{...}
std::vector<FieldDoc> trial_fields();     // trial{...}

}  // namespace exodyad::script
