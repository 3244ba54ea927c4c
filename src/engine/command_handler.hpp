#pragma once
// The commands of the script thread, applied between ticks (Engine's command queue): which one
// is accepted when, and what it changes. A refusal is an info event ("command X refused: why")
// and counted. The handler changes the loop's bookkeeping (the trial, the torque states, the
// coupling's target, the supervisor's latches, the session end) itself, and says what the
// devices and the controllers must do (CommandEffects), which the engine carries out, so that it
// runs, and is tested, without buses. No allocation.
#include <array>
#include <cstdint>

#include "coupling/coupling.hpp"
#include "engine/commands.hpp"
#include "engine/session_end.hpp"
#include "engine/supervisor.hpp"
#include "engine/tick_log.hpp"
#include "engine/tick_state.hpp"
#include "engine/torque_states.hpp"
#include "engine/trial_book.hpp"

namespace exodyad::engine {

// What the applied commands ask of each exo's drives and controller.
struct CommandEffects {
  std::array<bool, kExos> reset_wecc{};      // forget the previous command (torque from zero)
  std::array<bool, kExos> disable_drives{};  // drives back to Switched On
  std::array<bool, kExos> fault_reset{};     // drives in Fault: reset them
};

// The loop's parts a command acts on.
struct CommandTargets {
  TrialBook& trial;
  TorqueStates& torque;
  coupling::Coupling& coupling;
  Supervisor& supervisor;
  SessionEnd& session_end;
  TickLog& log;
  std::array<const char*, kExos> names;  // the exos' names, for messages
};

class CommandHandler {
 public:
  // True if applied; a refused command is logged and counted.
  bool apply(const Command& c, const TickState& s, CommandTargets& t, CommandEffects& effects);

  // Whether a condition that raised a latched fault still holds (clear_faults is refused then):
  // PDOs still missing, a channel bus-off, the log failed, or the supervisor's own conditions.
  static bool fault_condition_holds(const TickState& s, const CommandTargets& t, char* why,
                                    std::size_t n);

  std::uint64_t applied() const { return applied_; }
  std::uint64_t rejected() const { return rejected_; }
  // Why the last refused command was refused ("" before the first refusal).
  const char* last_refusal() const { return last_refusal_; }

 private:
  bool refuse(const Command& c, const char* reason, CommandTargets& t, const TickLog::Stamp& at);
  bool set_target(const Command& c, CommandTargets& t, const TickLog::Stamp& at);
  bool clear_faults(const Command& c, const TickState& s, CommandTargets& t,
                    CommandEffects& effects, const TickLog::Stamp& at);

  std::uint64_t applied_ = 0, rejected_ = 0;
  char last_refusal_[160] = {};
};

}  // namespace exodyad::engine
