#pragma once
// The operator's side of a run, on the script thread: the live status line (redrawn in place on
// a terminal, or one line every few seconds into a file or pipe) and the answers to the
// protocol's prompts, read from the operator's input without blocking the engine. EngineHost
// owns one; what it shows comes from the engine's snapshot, what it reads goes into the log
// through the host.
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>

#include "engine/snapshot.hpp"

namespace exodyad::script {

// How the status line is shown: not at all, one line updated in place (a terminal), or a line
// every period s of wall time.
enum class StatusMode : std::uint8_t { kNone, kTerminal, kLines };

// The names of the faults set in `faults` (engine::FaultKind bits), ", "-separated, as the
// supervisor's table spells them ("estop, heartbeat_lost"); "" for none.
std::string fault_names(std::uint32_t faults);

// The status line of a snapshot, without the terminal's control characters:
// "t 12 s | trial 3/7 walk, 48 s left | A left stance, B flying | K hip 30, knee 10 Nm/rad |
// tau_int RMS A 1.2, B 0.8 Nm | dead-man A held, B held | e-stop A off, B off". planned_trials 0:
// unknown (no "/7").
std::string status_text(const engine::Snapshot& s, int planned_trials, double trial_duration);

// The handles' buttons of a snapshot, the alarming state in capitals:
// "dead-man A held, B RELEASED | e-stop A off, B PRESSED" ("none" where none is configured).
std::string handle_text(const engine::Snapshot& s);

class OperatorTerminal {
 public:
  OperatorTerminal(std::ostream& out, int input_fd, StatusMode mode, double period);

  // Shows line() when the line's period has passed; force: at once (a trial began or ended),
  // except that lines into a file are at least 0.5 s apart.
  void show_status(const std::function<std::string()>& line, bool force);
  // Ends the line drawn in place, so what follows starts on a line of its own.
  void end_status_line();

  // Shows the protocol's prompt and reads the operator's answer, a line without its trailing
  // blanks. Polls the input so that keep_waiting() runs at least every 100 ms (the engine's
  // loop ticks on; in stepped mode the simulated time simply waits) and a Ctrl-C is never
  // missed; nullopt when keep_waiting() says no, at the end of the input or on a read error.
  // `choices` is the line under the text.
  std::optional<std::string> ask(const std::string& text, const std::function<bool()>& keep_waiting,
                                 const char* choices = kPromptChoices);
  static constexpr const char* kPromptChoices = "[Enter: continue, 'abort': end the session]";

 private:
  std::optional<std::string> read_line(const std::function<bool()>& keep_waiting);

  std::ostream& out_;
  int input_fd_;
  StatusMode mode_;
  double period_;
  bool status_shown_ = false;
  double last_status_wall_ = -1e9;
};

}  // namespace exodyad::script
