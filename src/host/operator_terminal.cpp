#include "host/operator_terminal.hpp"

#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <ostream>

#include "script/text.hpp"

namespace exodyad::script {
namespace {

double wall_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string fixed(double v, int decimals) {
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

const char* contact_text(model::Contact c) {
  switch (c) {
    case model::Contact::Flying:
      return "flying";
    case model::Contact::LeftStance:
      return "left stance";
    case model::Contact::RightStance:
      return "right stance";
    case model::Contact::DoubleStance:
      return "double stance";
  }
  return "?";
}

}  // namespace

std::string fault_names(std::uint32_t bits) {
  std::string out;
  for (int k = 0; k < engine::kFaultKinds; ++k)
    if (bits & (1u << k)) {
      if (!out.empty()) out += ", ";
      out += engine::rule(static_cast<engine::FaultKind>(k)).name;
    }
  return out;
}

std::string handle_text(const engine::Snapshot& s) {
  const auto button = [](engine::ButtonState b, const char* up, const char* down) {
    return b == engine::ButtonState::kAbsent    ? "none"
           : b == engine::ButtonState::kPressed ? down
                                                : up;
  };
  const engine::ExoSnapshot& a = s.exo[0];
  const engine::ExoSnapshot& b = s.exo[1];
  return std::string("dead-man A ") + button(a.dead_man, "RELEASED", "held") + ", B " +
         button(b.dead_man, "RELEASED", "held") + " | e-stop A " +
         button(a.estop, "off", "PRESSED") + ", B " + button(b.estop, "off", "PRESSED");
}

std::string status_text(const engine::Snapshot& s, int planned_trials, double trial_duration) {
  std::string line = "t " + fixed(s.time, 0) + " s | ";
  if (s.trial != 0) {
    line += "trial " + std::to_string(s.trial);
    if (planned_trials > 0) line += "/" + std::to_string(planned_trials);
    // Appended piece by piece: GCC 12 sees a false overlap (-Wrestrict) in the one expression.
    line.append(" ").append(s.trial_name).append(", ");
    line += fixed(std::max(0.0, trial_duration - s.trial_time), 0) + " s left";
  } else {
    line += "between trials";
  }
  line += " | A " + std::string(contact_text(s.exo[0].gait.contact)) + ", B " +
          contact_text(s.exo[1].gait.contact);
  // The gains acting now: the larger of the two users' channels (a unidirectional coupling
  // acts on one of them only).
  const auto& a = s.exo[0];
  const auto& b = s.exo[1];
  const double k_hip = std::max(a.coupling_k[0], b.coupling_k[0]);
  const double k_knee = std::max(a.coupling_k[1], b.coupling_k[1]);
  const double task = std::max(a.task_k[1], b.task_k[1]);
  if (task > 0) {
    line += " | Ky " + fixed(task, 0) + " N/m";
  } else {
    line += " | K hip " + fixed(k_hip, 0) + ", knee " + fixed(k_knee, 0) + " Nm/rad";
  }
  const auto rms = [](const engine::ExoSnapshot& e) {
    double m = 0;
    for (double v : e.tau_int_rms) m = std::max(m, v);
    return m;
  };
  line += " | tau_int RMS A " + fixed(rms(a), 1) + ", B " + fixed(rms(b), 1) + " Nm";
  line += " | " + handle_text(s);
  if (s.level != engine::Reaction::kNone) line += " | FAULT " + fault_names(s.faults);
  return line;
}

OperatorTerminal::OperatorTerminal(std::ostream& out, int input_fd, StatusMode mode, double period)
    : out_(out), input_fd_(input_fd), mode_(mode), period_(period) {}

void OperatorTerminal::show_status(const std::function<std::string()>& line, bool force) {
  if (mode_ == StatusMode::kNone) return;
  const double now = wall_seconds();
  const double period = mode_ == StatusMode::kTerminal ? 0.2 : period_;
  if (!force && now - last_status_wall_ < period) return;
  if (force && mode_ == StatusMode::kLines && now - last_status_wall_ < 0.5) return;
  last_status_wall_ = now;
  if (mode_ == StatusMode::kTerminal) {
    out_ << "\r" << line() << "\x1b[K" << std::flush;
    status_shown_ = true;
  } else {
    out_ << line() << "\n" << std::flush;
  }
}

void OperatorTerminal::end_status_line() {
  if (!status_shown_) return;
  out_ << "\n" << std::flush;
  status_shown_ = false;
}

std::optional<std::string> OperatorTerminal::ask(const std::string& text,
                                                 const std::function<bool()>& keep_waiting,
                                                 const char* choices) {
  end_status_line();
  out_ << "\n>> " << printable(text, "   ") << "\n   " << choices << " " << std::flush;
  return read_line(keep_waiting);
}

std::optional<std::string> OperatorTerminal::read_line(const std::function<bool()>& keep_waiting) {
  std::string line;
  for (;;) {
    if (!keep_waiting()) return std::nullopt;
    pollfd p{input_fd_, POLLIN, 0};
    const int n = ::poll(&p, 1, 100);
    if (n < 0 && errno != EINTR) return std::nullopt;
    if (n <= 0) continue;
    char c = 0;
    const ssize_t got = ::read(input_fd_, &c, 1);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) return std::nullopt;  // end of input
    if (c == '\n') break;
    if (c != '\r') line += c;
  }
  while (!line.empty() && (line.back() == ' ' || line.back() == '\t')) line.pop_back();
  return line;
}

}  // namespace exodyad::script
