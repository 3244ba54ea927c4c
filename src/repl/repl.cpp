#include "repl/repl.hpp"

#include <signal.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <thread>

#include "host/engine_host.hpp"
#include "repl/repl_commands.hpp"
#include "repl/repl_lua.hpp"
#include "repl/repl_params.hpp"
#include "script/errors.hpp"
#include "script/liveness.hpp"

namespace exodyad::script {
namespace {

std::atomic<bool> g_interrupt{false};
std::atomic<bool> g_terminate{false};
struct sigaction g_old_int, g_old_term, g_old_hup;

extern "C" void on_repl_signal(int sig) {
  note_signal();  // the session's watchdog sees it too
  if (sig == SIGINT)
    g_interrupt.store(true);
  else
    g_terminate.store(true);
}

constexpr double kRad2Deg = 180.0 / 3.14159265358979323846;

std::string fixed(double v, int decimals) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, std::abs(v) < 0.5e-9 ? 0.0 : v);
  return buf;
}

std::string four(const std::array<double, 4>& v, double scale, int decimals) {
  std::string s;
  for (int j = 0; j < 4; ++j) {
    if (j) s += ' ';
    s += fixed(v[j] * scale, decimals);
  }
  return s;
}

const char* contact_name(model::Contact c) {
  static constexpr const char* kNames[] = {"flying", "left stance", "right stance",
                                           "double stance"};
  const auto i = static_cast<std::size_t>(c);
  return i < std::size(kNames) ? kNames[i] : "?";
}

// The gains the coupling layer applies now on the channel acting on A and on B: what the step
// rule measures a change from.
std::array<coupling::Gains, 2> applied_gains(const engine::Snapshot& s) {
  std::array<coupling::Gains, 2> g;
  for (std::size_t i = 0; i < 2; ++i) {
    const engine::ExoSnapshot& e = s.exo[i];
    for (int j = 0; j < 4; ++j) {
      const auto k = static_cast<std::size_t>(j);
      g[i].joint.K[j] = e.coupling_k[k];
      g[i].joint.C[j] = e.coupling_c[k];
      g[i].joint.q0[j] = e.coupling_q0[k];
    }
    for (int a = 0; a < 2; ++a) {
      const auto k = static_cast<std::size_t>(a);
      g[i].task.K[a] = e.task_k[k];
      g[i].task.C[a] = e.task_c[k];
      g[i].task.r0[a] = e.task_r0[k];
    }
  }
  return g;
}

std::string faults_text(std::uint32_t bits) {
  return bits == 0 ? std::string("none") : fault_names(bits);
}

}  // namespace

// ---- signals -----------------------------------------------------------------------------------

ReplSignals::ReplSignals() {
  g_interrupt.store(false);
  g_terminate.store(false);
  struct sigaction sa = {};
  sa.sa_handler = &on_repl_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: poll() returns at once
  sigaction(SIGINT, &sa, &g_old_int);
  sigaction(SIGTERM, &sa, &g_old_term);
  sigaction(SIGHUP, &sa, &g_old_hup);
}
ReplSignals::~ReplSignals() {
  sigaction(SIGINT, &g_old_int, nullptr);
  sigaction(SIGTERM, &g_old_term, nullptr);
  sigaction(SIGHUP, &g_old_hup, nullptr);
}
bool ReplSignals::take_interrupt() { return g_interrupt.exchange(false); }
bool ReplSignals::interrupt_pending() { return g_interrupt.load(); }
bool ReplSignals::terminate_requested() { return g_terminate.load(); }

// ---- the session
// ---------------------------------------------------------------------------------

Repl::Repl(EngineHost& host, ReplOptions options) : host_(host), options_(std::move(options)) {
  lua_ = std::make_unique<Lua>(*this, host);
}

Repl::Repl(EngineHost& host, Sandbox& protocol_sandbox, ReplOptions options)
    : host_(host), options_(std::move(options)), during_protocol_(true) {
  lua_ = std::make_unique<Lua>(*this, protocol_sandbox);
}

const coupling::CouplingSettings& Repl::target() const { return host_.coupling_target(); }

Repl::~Repl() = default;

std::ostream& Repl::out() const { return options_.out ? *options_.out : std::cout; }

std::string Repl::prompt() const {
  return pending_.empty() ? options_.prompt : options_.continuation_prompt;
}

std::vector<std::string> Repl::completions() const {
  std::vector<std::string> c = repl_command_words();
  const auto& keys = param_key_names();
  c.insert(c.end(), keys.begin(), keys.end());
  const std::vector<std::string> names = lua_->names();
  c.insert(c.end(), names.begin(), names.end());
  return c;
}

void Repl::run() {
  while (step(0.1)) {
  }
  reader_.reset();  // history saved, the terminal back to normal
}

bool Repl::step(double timeout) {
  host_.pulse();
  if (!started_) {
    started_ = true;
    LineReaderOptions lo;
    lo.fd = options_.input_fd;
    lo.out = options_.out;
    lo.history_file = options_.history_file;
    lo.completions = [this] { return completions(); };
    reader_ = make_line_reader(lo);
    reader_->start_line(prompt());
  }
  if (quit_ || !reader_) return false;
  std::vector<std::string> lines;
  const bool more = reader_->poll(timeout, lines);
  if (ReplSignals::take_interrupt() && lines.empty()) {  // Ctrl-C at the prompt
    pending_.clear();
    reader_->discard_line();
    reader_->start_line(prompt());
  }
  for (const std::string& line : lines) {
    feed(line);
    if (quit_ || ReplSignals::terminate_requested()) break;
    reader_->start_line(prompt());
  }
  watch_safety();
  if (ReplSignals::terminate_requested()) {
    out() << "\nterminated: closing the session\n";
    quit_ = true;
  } else if (!more && !quit_) {
    out() << "\n";  // Ctrl-D: the prompt's line ends
    quit_ = true;
  }
  if (quit_) reader_.reset();  // history saved, the terminal back to normal at once
  return !quit_;
}

void Repl::feed(const std::string& line) {
  if (pending_.empty()) {
    ReplCommand c;
    try {
      c = parse_repl_command(line);
    } catch (const ScriptError& e) {
      out() << e.reason() << "\n";
      if (reader_) reader_->remember(line);
      return;
    }
    if (c.kind != ReplCommandKind::kLua && reader_) reader_->remember(line);
    switch (c.kind) {
      case ReplCommandKind::kLua:
        break;
      case ReplCommandKind::kHelp:
        return show_help();
      case ReplCommandKind::kKeys:
        return show_keys();
      case ReplCommandKind::kState:
        return show_state();
      case ReplCommandKind::kCoupling:
        return show_coupling();
      case ReplCommandKind::kSet:
        (void)set_text(c.key, c.value);
        return;
      case ReplCommandKind::kOff:
        return off();
      case ReplCommandKind::kMark:
        return mark(c.value);
      case ReplCommandKind::kClear:
        return clear();
      case ReplCommandKind::kQuit:
        quit_ = true;
        return;
    }
    if (line.find_first_not_of(" \t\r") == std::string::npos) return;
  }
  const std::string chunk = pending_.empty() ? line : pending_ + "\n" + line;
  if (lua_->evaluate(chunk) == Lua::Outcome::kIncomplete) {
    pending_ = chunk;
    return;
  }
  pending_.clear();
  if (reader_) reader_->remember(chunk);
  ReplSignals::take_interrupt();  // a Ctrl-C that stopped the command is used up
}

// ---- the vocabulary ----------------------------------------------------------------------------

void Repl::show_help() {
  out() << command_help_text()
        << "  Ctrl-C interrupts the command (or drops the line); it never changes the coupling.\n"
        << std::flush;
}

void Repl::show_keys() {
  for (const std::string& k : param_key_help()) out() << "  " << k << "\n";
  out() << "  steps: at most " << fixed(options_.max_step * 100, 0)
        << " % of the applied value per change (of the limit from 0)\n";
}

void Repl::show_state() {
  const engine::Snapshot s = host_.engine().snapshot();
  out() << "time " << fixed(s.time, 2) << " s | "
        << (s.trial ? "trial " + std::to_string(s.trial) + " '" + s.trial_name + "' " +
                          fixed(s.trial_time, 1) + " s"
                    : std::string("no trial"))
        << " | torque " << (s.torque_enabled ? "enabled" : "off") << " | coupling "
        << (s.coupling_ramping  ? "ramping"
            : s.coupling_active ? "active"
                                : "idle")
        << " | safety " << engine::to_string(s.level) << " | faults " << faults_text(s.faults)
        << "\n";
  for (int i = 0; i < 2; ++i) {
    const engine::ExoSnapshot& e = s.exo[i];
    out() << (i == 0 ? "A" : "B") << ": " << contact_name(e.gait.contact) << ", stance factor "
          << fixed(e.gait.stance_factor, 2) << ", heel strikes " << e.heel_strikes[0] << "/"
          << e.heel_strikes[1] << ", torque " << engine::to_string(e.torque) << ", dead-man "
          << (e.dead_man == engine::ButtonState::kPressed ? "held" : engine::to_string(e.dead_man))
          << ", e-stop " << engine::to_string(e.estop)
          << (e.faults ? ", faults " + faults_text(e.faults) : std::string()) << "\n";
    std::array<double, 4> q{}, tau{};
    for (int j = 0; j < 4; ++j) {
      q[j] = e.q[j + 1];
      tau[j] = e.tau_int[j + 1];
    }
    out() << "   q [hipL kneeL hipR kneeR] " << four(q, kRad2Deg, 1) << " deg, pitch "
          << fixed(e.q[0] * kRad2Deg, 1) << " deg\n"
          << "   tau_int " << four(tau, 1, 2) << " Nm (rms 1 s " << four(e.tau_int_rms, 1, 2)
          << ")\n"
          << "   coupling applied K " << four(e.coupling_k, 1, 1) << " Nm/rad, C "
          << four(e.coupling_c, 1, 1) << " Nms/rad, neutral " << four(e.coupling_q0, kRad2Deg, 1)
          << " deg\n";
  }
  out() << std::flush;
}

std::string Repl::coupling_summary() const { return describe_coupling(target()); }

void Repl::show_coupling() {
  const auto& l = host_.effective_limits().coupling;
  const coupling::CouplingSettings& current = target();
  const engine::Snapshot s = host_.engine().snapshot();
  out() << "target: " << coupling_summary() << "\n"
        << "state: "
        << (s.coupling_ramping  ? "ramping"
            : s.coupling_active ? "active"
                                : "idle")
        << " (applied on A: K " << four(s.exo[0].coupling_k, 1, 1) << " Nm/rad; on B: K "
        << four(s.exo[1].coupling_k, 1, 1) << " Nm/rad)\n"
        << "limits: joint K <= " << fixed(l.joint_k_max, 0)
        << " Nm/rad, C <= " << fixed(l.joint_c_max, 0)
        << " Nms/rad, |neutral| <= " << fixed(l.joint_q0_max * kRad2Deg, 0)
        << " deg; task K <= " << fixed(l.task_k_max, 0) << " N/m, C <= " << fixed(l.task_c_max, 0)
        << " Ns/m; steps <= " << fixed(options_.max_step * 100, 0) << " % per change\n"
        << "ramps: K " << fixed(current.ramp.joint_k, 0) << " Nm/rad per s, C "
        << fixed(current.ramp.joint_c, 0) << " Nms/rad per s, task K "
        << fixed(current.ramp.task_k, 0) << " N/m per s\n"
        << std::flush;
}

void Repl::refusal(const std::string& what, const std::string& reason, bool show) {
  if (show) out() << "refused: " << reason << "\n" << std::flush;
  (void)host_.engine().log_event(log::EventKind::Info, "repl: refused " + what + ": " + reason);
}

std::string Repl::apply(const coupling::CouplingSettings& target, const std::string& shown) {
  const engine::CommandResult r = host_.set_coupling(target, log::ParamSource::Repl);
  if (!r) return r.reason.empty() ? "the engine does not take commands (queue full)" : r.reason;
  (void)host_.engine().log_event(log::EventKind::Info, "repl: " + shown);
  return "";
}

std::string Repl::set_text(const std::string& key, const std::string& value, bool show_refusal) {
  const std::string what = "set " + key + " " + value;
  try {
    const ParamKey k = parse_param_key(key);
    // A protocol holds transparency between its trials (rests, prompts): the REPL changes the
    // running trial's coupling only (which its end ramps out).
    if (during_protocol_ && !host_.trial_open())
      throw ScriptError("",
                        "no trial is running: between trials the protocol holds "
                        "transparency; change the coupling during a trial");
    const ChangeRules rules{host_.effective_limits(), host_.hardware_limits(), options_.max_step,
                            applied_gains(host_.engine().snapshot())};
    ParamChange change;
    if (k.quantity == ParamQuantity::kDirection) {
      change = plan_direction(target(), value, rules);
    } else {
      const std::optional<double> v = parse_number(value);
      if (!v) throw ScriptError("", key + ": '" + value + "' is not a number");
      change = plan_change(target(), k, *v, rules);
    }
    if (change.no_change) {
      out() << change.shown << "\n" << std::flush;
      return "";
    }
    if (const std::string why = apply(change.target, change.shown); !why.empty()) {
      refusal(what, why, show_refusal);
      return why;
    }
    out() << change.shown << "\n" << std::flush;
    return "";
  } catch (const ScriptError& e) {
    refusal(what, e.reason(), show_refusal);
    return e.reason();
  }
}

void Repl::set_value(const std::string& key, double number, const std::string* word) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", number);
  const std::string why = set_text(key, word ? *word : std::string(buf), false);
  if (!why.empty()) throw ScriptError("", "refused: " + why);
}

void Repl::off() {
  const coupling::CouplingSettings current = target();
  if (current.space == coupling::Space::None) {
    out() << "the coupling is already none\n" << std::flush;
    return;
  }
  coupling::CouplingSettings none;
  none.ramp = current.ramp;
  const std::string shown = "off: " + describe_coupling(current) + " -> none (ramp " +
                            fixed(ramp_time(current, none), 1) + " s)";
  if (const std::string why = apply(none, shown); !why.empty()) return refusal("off", why, true);
  out() << shown << "\n" << std::flush;
}

void Repl::mark(const std::string& label) {
  const engine::CommandResult r = host_.engine().mark(label);
  if (!r) {
    out() << "mark: " << r.reason << "\n";
    return;
  }
  out() << "marked at " << fixed(host_.now(), 2) << " s\n" << std::flush;
}

void Repl::clear() {
  const EngineHost::ClearResult r = host_.clear_faults();
  out() << (r.cleared ? "" : "refused: ") << r.message << "\n" << std::flush;
}

void Repl::watch_safety() {
  const engine::Snapshot s = host_.engine().snapshot();
  if (s.faults == faults_reported_) return;
  if (s.faults & ~faults_reported_)
    out() << "\nsafety: " << engine::to_string(s.level) << " (faults " << faults_text(s.faults)
          << "); the coupling is off, see 'state', then 'clear' once the cause is gone\n"
          << std::flush;
  faults_reported_ = s.faults;
}

}  // namespace exodyad::script
