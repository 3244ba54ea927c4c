// What stands between start-up and torque on real exos (exodyad-safety(7), BEFORE A SESSION):
// the button test, in which the tool sees each handle's e-stop and dead-man switch pressed and
// released while the torque is off, and the torque prompt, which nothing but the operator's
// 'yes' answers (a protocol's prompts answered by --yes never reach it). And the operator's
// recovery, clear_faults, which the torque prompt and the REPL offer.
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "host/engine_host.hpp"
#include "script/text.hpp"

namespace exodyad::script {
namespace {

const char* color(int button) {
  static constexpr std::array<const char*, 4> kColors = {"red", "blue", "yellow", "green"};
  return button >= 0 && button < 4 ? kColors[static_cast<std::size_t>(button)] : "?";
}

engine::ButtonState button_of(const engine::Snapshot& s, int exo, bool estop) {
  return estop ? s.exo[exo].estop : s.exo[exo].dead_man;
}

constexpr const char* kTorqueQuestion =
    "users standing in the exos, hands on the handles, dead-man switches held: enable torque?";
constexpr const char* kTorqueChoices =
    "['yes': enable torque, 'clear': clear the faults, 'abort': end the session]";

}  // namespace

bool EngineHost::operator_present() {
  pulse();
  return interrupts_.load() == 0 && !writer_->failed();
}

void EngineHost::decline(const std::string& why) {
  torque_declined_ = true;
  log_event(log::EventKind::Info, "torque not enabled: " + why);
  throw HostError("torque not enabled: " + why);
}

void EngineHost::button_test() {
  out() << "button test: press and release each handle's e-stop and dead-man switch when asked "
           "(torque is off; "
        << detail::format_number(options_.button_test_timeout) << " s for each)\n"
        << std::flush;
  log_event(log::EventKind::Info, "button test begins");
  // The dead-man switch first: the user holds it again while the e-stop is tested, so that both
  // are held when the torque prompt comes.
  for (int exo = 0; exo < engine::kExos; ++exo) {
    test_button(exo, false);
    test_button(exo, true);
  }
  out() << "button test passed\n" << std::flush;
  log_event(log::EventKind::Info, "button test passed");
}

void EngineHost::test_button(int exo, bool estop) {
  const devices::HandleConfig& handle = hw_.dyad.exo[exo].hw.handle;
  const std::string who = "exo " + hw_.dyad.exo[exo].hw.name;
  const std::string name = estop ? "e-stop" : "dead-man switch";
  if (button_of(engine_->snapshot(), exo, estop) == engine::ButtonState::kAbsent) {
    out() << "button test: " << who << " has no " << name << " (none configured)\n";
    log_event(log::EventKind::Info, "button test: " + who + " has no " + name);
    return;
  }
  const std::string what =
      name + " (" + color(estop ? handle.estop_button : handle.dead_man_button) + " button)";
  using B = engine::ButtonState;
  struct Step {
    B want;
    const char* ask;   // what the operator is asked to do
    const char* seen;  // what the tool saw
  };
  std::vector<Step> steps;
  if (button_of(engine_->snapshot(), exo, estop) == B::kPressed)
    steps.push_back({B::kReleased, "release (it is pressed)", "released"});
  steps.push_back({B::kPressed, "press", "pressed"});
  steps.push_back({B::kReleased, "release", "released"});
  for (const Step& step : steps) {
    out() << "button test: " << who << ": " << step.ask << " the " << what << "\n" << std::flush;
    const double deadline = engine_->now() + options_.button_test_timeout;
    while (button_of(engine_->snapshot(), exo, estop) != step.want) {
      if (!operator_present()) decline("the button test was interrupted");
      if (engine_->now() >= deadline) {
        const std::string why = who + "'s " + name + " was not seen " + step.seen + " within " +
                                detail::format_number(options_.button_test_timeout) +
                                " s: check the handle (node " + std::to_string(handle.node) +
                                ") and the description's handle buttons";
        log_event(log::EventKind::Info, "button test failed: " + why);
        throw HostError("button test failed: " + why + "; torque stays off");
      }
      tick_or_sleep(engine_->config().period());
    }
    out() << "button test: " << who << ": " << name << " " << step.seen << "\n" << std::flush;
    log_event(log::EventKind::Info, "button test: " + who + " " + name + " " + step.seen);
  }
}

void EngineHost::ask_to_enable_torque() {
  for (;;) {
    const engine::Snapshot s = engine_->snapshot();
    std::string text = std::string(kTorqueQuestion) + "\n" + handle_text(s);
    if (s.faults != 0)
      text += "\nfaults latched: " + fault_names(s.faults) +
              " ('clear' clears them: both dead-man switches held, both e-stops off)";
    log_event(log::EventKind::Prompt, kTorqueQuestion);
    const std::optional<std::string> answer = terminal_.ask(
        text, [this] { return operator_present(); }, kTorqueChoices);
    if (!answer) {
      log_event(log::EventKind::Answer, "(no answer)");
      decline(interrupts_.load() > 0 ? "interrupted at the torque prompt"
                                     : "no answer at the torque prompt (input closed)");
    }
    log_event(log::EventKind::Answer, answer->empty() ? "(Enter)" : *answer);
    if (*answer == "abort") decline("the operator answered 'abort' at the torque prompt");
    if (*answer == "clear") {
      const ClearResult r = clear_faults();
      out() << (r.cleared ? "" : "clear refused: ") << r.message << "\n";
      continue;
    }
    if (*answer != "yes") {
      out() << "type 'yes' to enable torque, 'clear' or 'abort'\n";
      continue;
    }
    const engine::Snapshot now = engine_->snapshot();
    std::string released;
    for (int i = 0; i < engine::kExos; ++i)
      if (now.exo[i].dead_man == engine::ButtonState::kReleased)
        released += (released.empty() ? "" : ", ") + hw_.dyad.exo[i].hw.name;
    if (now.faults != 0) {
      out() << "faults are latched (" << fault_names(now.faults) << "): 'clear' first\n";
    } else if (!released.empty()) {
      out() << "the dead-man switch is released on exo " << released
            << ": torque would stop that exo at once; hold it, then 'yes'\n";
    } else {
      return;
    }
  }
}

void EngineHost::drain_commands(double timeout) {
  const double until = engine_->now() + timeout;
  for (;;) {
    const engine::Snapshot s = engine_->snapshot();
    if (s.commands_applied + s.commands_rejected >= engine_->commands_pushed()) return;
    if (engine_->now() >= until) throw HostError("the engine does not take commands");
    tick_or_sleep(engine_->config().period());
  }
}

EngineHost::ClearResult EngineHost::clear_faults() {
  drain_commands(1.0);
  const engine::Snapshot before = engine_->snapshot();
  push(
      "clear_faults", [this] { return engine_->clear_faults(); }, "");
  drain_commands(1.0);
  const engine::Snapshot after = engine_->snapshot();
  if (after.commands_rejected > before.commands_rejected) return {false, after.last_refusal};
  bool stopped = false;
  for (const engine::ExoSnapshot& e : before.exo)
    stopped = stopped || e.stopped || e.torque == engine::TorqueState::kStopped;
  if (before.faults == 0 && !stopped) return {true, "nothing to clear"};
  return {true,
          "faults cleared" +
              (before.faults ? " (" + fault_names(before.faults) + ")" : std::string()) +
              ": transparency, coupling none" +
              (stopped ? "; a stopped exo stays torque-off until torque is enabled again" : "")};
}

}  // namespace exodyad::script
