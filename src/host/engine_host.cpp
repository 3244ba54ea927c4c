#include "host/engine_host.hpp"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <iostream>
#include <thread>

#include "host/engine_host_feedback.hpp"
#include "script/liveness.hpp"
#include "script/text.hpp"
#include "version.hpp"

namespace exodyad::script {
namespace {

log::CouplingGains gains_of(const coupling::Gains& g) {
  log::CouplingGains out;
  for (int j = 0; j < 4; ++j) {
    out.k[static_cast<std::size_t>(j)] = g.joint.K[j];
    out.c[static_cast<std::size_t>(j)] = g.joint.C[j];
    out.q0[static_cast<std::size_t>(j)] = g.joint.q0[j];
  }
  for (int a = 0; a < 2; ++a) {
    out.task_k[static_cast<std::size_t>(a)] = g.task.K[a];
    out.task_c[static_cast<std::size_t>(a)] = g.task.C[a];
    out.task_r0[static_cast<std::size_t>(a)] = g.task.r0[a];
  }
  return out;
}

log::TrialInfo trial_info(const TrialSpec& t) {
  log::TrialInfo info;
  info.index = t.index;
  info.name = t.name;
  info.planned_duration = t.duration;
  info.description = t.description;
  const coupling::CouplingSettings& c = t.coupling;
  info.coupling.space = static_cast<log::CouplingSpace>(c.space);
  info.coupling.direction = static_cast<log::CouplingDirection>(c.direction);
  info.coupling.gains = gains_of(c.gains);
  info.coupling.gains_b = gains_of(c.gains_b);
  if (t.feedback) {
    info.feedback.enabled = true;
    info.feedback.user = t.feedback->user == User::A ? 0 : 1;
    info.feedback.left_leg = t.feedback->leg == model::Leg::Left;
    info.feedback.scale_x = t.feedback->scale.x();
    info.feedback.scale_y = t.feedback->scale.y();
  }
  return info;
}

// The coupling enums are mirrored one to one by the log layer's (session_info.hpp).
static_assert(static_cast<int>(coupling::Space::Task) ==
              static_cast<int>(log::CouplingSpace::Task));
static_assert(static_cast<int>(coupling::Direction::Asymmetric) ==
              static_cast<int>(log::CouplingDirection::Asymmetric));

log::SessionConfig session_config(const HardwareDescription& hw, log::SessionConfig c) {
  log::SessionInfo& i = c.info;
  i.hardware_name = hw.file.empty() ? hw.name : hw.file;
  i.hardware_description = hw.text;
  i.software_version = kVersion;
  i.rate_hz = hw.dyad.rate_hz;
  for (int u = 0; u < engine::kExos; ++u) {
    log::UserInfo& user = i.users[static_cast<std::size_t>(u)];
    user.id = std::string(1, u == 0 ? 'A' : 'B');
    if (hw.simulated) {
      const std::string& file = hw.user_files[static_cast<std::size_t>(u)];
      user.profile = "simulated user '" + hw.simulator.users[u].name + "' (" +
                     (file.empty() ? std::string("built-in") : file) + ")";
    } else {
      user.profile = "exo " + hw.dyad.exo[u].hw.name + " on " + hw.dyad.exo[u].hw.can_interface;
    }
  }
  return c;
}

}  // namespace

std::vector<std::unique_ptr<log::LockFile>> lock_buses(const HardwareDescription& hw) {
  std::vector<std::unique_ptr<log::LockFile>> locks;
  if (hw.simulated) return locks;
  const engine::DyadConfig& dyad = hw.dyad;
  std::vector<std::string> names;
  for (const engine::ExoConfig& exo : dyad.exo) {
    names.push_back(exo.hw.can_interface);
    if (exo.hw.imu.present && exo.hw.imu.separate_channel) names.push_back(exo.hw.imu_interface);
  }
  std::sort(names.begin(), names.end());
  names.erase(std::unique(names.begin(), names.end()), names.end());
  for (const std::string& name : names) {
    const std::filesystem::path file = bus_lock_path(name);
    log::LockFile::Attempt a = log::LockFile::try_acquire(file);
    if (a.error != 0)
      throw HostError(log::io_error(file, "cannot lock the CAN interface '" + name + "'", a.error));
    if (!a.lock)
      throw HostError("CAN interface '" + name + "' is in use by another exodyad run" +
                      log::pid_note(a.holder) + ": one master per bus (" + file.string() + ")");
    locks.push_back(std::move(a.lock));
  }
  return locks;
}

std::filesystem::path bus_lock_path(std::string_view interface) {
  // Kernel interface names may hold characters a file name should not: escape all but the
  // usual ones, so two names never share a lock.
  std::string file = "exodyad-";
  for (const char c : interface) {
    if (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.') {
      file += c;
    } else {
      char hex[4];
      std::snprintf(hex, sizeof hex, "%%%02X", static_cast<unsigned char>(c));
      file += hex;
    }
  }
  file += ".lock";
  const char* dir = ::access("/run/lock", W_OK | X_OK) == 0 ? "/run/lock" : "/tmp";
  return std::filesystem::path(dir) / file;
}

EngineHost::EngineHost(const HardwareDescription& hw, EngineHostOptions options)
    : hw_(hw),
      options_(std::move(options)),
      terminal_(out(), options_.input_fd, options_.status, options_.status_period) {
  if (options_.clock == engine::ClockKind::kStepped && !hw_.simulated)
    throw std::invalid_argument(
        "the stepped clock (--fast) needs the simulated dyad: real exos run in real time");
  feedback_ =
      std::make_unique<Feedback>(hw_.feedback_reference, options_.serve_display || hw_.simulated);
  // Before the folder exists: a bad configuration leaves nothing behind.
  validate_dyad(hw_);
  if (options_.clock == engine::ClockKind::kRealTime) validate_for_real_time(hw_);
  backends::SimulatedBackend* simulated = nullptr;
  std::unique_ptr<engine::BusBackend> backend = make_backend(hw_, &simulated);
  bus_locks_ = lock_buses(hw_);
  writer_ = log::SessionWriter::create(session_config(hw_, options_.session));
  engine::EngineOptions eo;
  eo.clock = options_.clock;
  eo.writer = writer_.get();
  eo.out = &out();
  eo.probe = options_.probe;
  engine_ = engine::Engine::create(hw_.dyad, std::move(backend), std::move(eo));
  feedback_->attach(*engine_, simulated);
}

EngineHost::~EngineHost() {
  try {
    finish();
  } catch (...) {
    // A destructor must not throw; finish() reported what it could.
  }
}

std::ostream& EngineHost::out() const { return options_.out ? *options_.out : std::cout; }

void EngineHost::start() {
  if (started_) return;
  try {
    bring_up();
  } catch (const HostError& e) {
    failure_ = e.what();
    throw;
  }
  started_ = true;
}

void EngineHost::bring_up() {
  // A safety bound the description overrides is said before anything moves, and logged.
  for (const engine::SafetyOverride& o : hw_.dyad.safety_overrides)
    out() << "safety override: " << o.key << ": " << o.reason << "\n";
  if (options_.serve_display) {
    display_ = std::make_unique<display::DisplayServer>(*feedback_);
    try {
      display_->start(options_.display);
    } catch (const display::DisplayError& e) {
      display_.reset();
      throw HostError(e.what());
    }
    out() << "display: " << display_->url()
          << " (full screen on user A's monitor for the trials with visual feedback)\n";
  }
  const engine::StartupResult r = engine_->start_up();
  if (!r.ok) throw HostError("start-up failed: " + r.message);
  for (const engine::SafetyOverride& o : hw_.dyad.safety_overrides)
    log_event(log::EventKind::Info, "safety override: " + o.key + ": " + o.reason);
  switch (
      options_.torque_start.value_or(hw_.simulated ? TorqueStart::kDirect : TorqueStart::kAsk)) {
    case TorqueStart::kDirect:
      break;
    case TorqueStart::kAsk:
      button_test();
      ask_to_enable_torque();
      break;
    case TorqueStart::kUnattended:
      out() << "torque enabled unattended (--enable-torque-unattended): no button test, no "
               "prompt; nobody may be in the exos\n";
      log_event(log::EventKind::Info,
                "torque enabled unattended: no button test, no torque prompt");
      break;
  }
  push(
      "enable_torque", [this] { return engine_->enable_torque(); }, "");
  const double until = engine_->now() + hw_.dyad.supervisor.enable_timeout + 1.0;
  while (!engine_->snapshot().torque_enabled && engine_->now() < until) {
    const engine::Snapshot s = engine_->snapshot();
    if (s.level != engine::Reaction::kNone) break;
    tick_or_sleep(engine_->config().period());
  }
  const engine::Snapshot s = engine_->snapshot();
  if (!s.torque_enabled)
    throw HostError("torque could not be enabled" +
                    (s.faults ? " (faults: " + fault_names(s.faults) + ")" : std::string()));
}

bool EngineHost::finish() {
  pulse();
  finishing_.store(true);
  if (finished_) return log_ok_;
  finished_ = true;
  end_status_line();
  if (trial_open_) end_trial(TrialEnd::Cancelled);
  if (engine_) {
    if (engine_->running()) {
      engine_->stop();  // orderly: ramp out, stop both exos, the loop thread ends
    } else if (engine_->started_up()) {
      (void)engine_->disable_torque();
      (void)engine_->wait_idle(2.0);
      engine_->run_ticks(2);  // the last events reach the log
    }
    loop_timing_ = engine_->loop_timing();
    writer_->record_loop_timing(*loop_timing_);
  }
  if (display_) display_->stop();
  log_ok_ = writer_->close();
  return log_ok_;
}

void EngineHost::pulse() noexcept {
  while (abandoned_.load()) ::pause();  // the process is exiting without this thread
  note_script_alive();
}

void EngineHost::abandon(const std::string& why) {
  abandoned_.store(true);
  if (engine_->running()) {
    engine_->stop();  // the loop ramps out and stops both exos, then its thread ends
    // The loop thread is gone, so this thread may be the event ring's producer now.
    (void)writer_->push(
        log::make_event(log::EventKind::Info, engine_->now(), -1, 0, "session abandoned: " + why));
    writer_->record_loop_timing(engine_->loop_timing());
  }
  if (display_) display_->stop();
  writer_->close();
}

void EngineHost::interrupt(bool escalate) noexcept {
  const int n = interrupts_.fetch_add(1) + 1;
  engine_->cancel();
  if (n > 1 && escalate) engine_->request_safe_stop();
}

EngineHost::Stop EngineHost::stop_reason() const {
  if (interrupts_.load() > 0) return Stop::kInterrupted;
  if (writer_->failed()) return Stop::kLogFailure;
  const engine::Snapshot s = engine_->snapshot();
  if (s.level != engine::Reaction::kNone || s.faults != 0) return Stop::kFault;
  return Stop::kNone;
}

std::string EngineHost::stop_message() const {
  switch (stop_reason()) {
    case Stop::kNone:
      return "";
    case Stop::kInterrupted:
      return interrupts_.load() > 1 ? "interrupted twice by the operator: safe stop"
                                    : "interrupted by the operator: coupling ramped down";
    case Stop::kLogFailure:
      return "the session log failed: " + writer_->failure_message();
    case Stop::kFault: {
      const engine::Snapshot s = engine_->snapshot();
      return std::string("stopped by the safety supervisor (") + engine::to_string(s.level) +
             "): " + fault_names(s.faults) + "; see events.csv";
    }
  }
  return "";
}

bool EngineHost::cancelled() const {
  if (interrupts_.load() > 0 || engine_->cancelled() || writer_->failed()) return true;
  const engine::Snapshot s = engine_->snapshot();
  return s.level != engine::Reaction::kNone || s.faults != 0;
}

void EngineHost::push(const char* what, const std::function<engine::CommandResult()>& command,
                      const std::string& where) {
  pulse();
  for (int attempt = 0; attempt < 5000; ++attempt) {
    const engine::CommandResult r = command();
    if (r) return;
    if (r.status == engine::CommandStatus::kRejected)
      throw ScriptError(where, std::string(what) + ": " + r.reason);
    tick_or_sleep(engine_->config().period());  // queue full: let the loop catch up
  }
  throw HostError(std::string(what) + ": the engine does not take commands (queue full)");
}

void EngineHost::tick_or_sleep(double seconds) {
  pulse();
  if (engine_->running()) {
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  } else if (engine_->started_up()) {
    engine_->run_ticks(std::max<std::uint64_t>(
        1, static_cast<std::uint64_t>(std::llround(seconds / engine_->config().period()))));
  }
}

void EngineHost::log_event(log::EventKind kind, const std::string& text) {
  if (!engine_->started_up()) return;
  push(
      "log", [&] { return engine_->log_event(kind, text); }, "");
}

void EngineHost::log_error(const std::string& message) {
  if (engine_->started_up()) log_event(log::EventKind::Info, "error: " + message);
}

void EngineHost::begin_protocol(const ProtocolInfo& info, const SafetyLimits& limits) {
  control::JointLimits joints = hw_.dyad.exo[0].wecc.limits;  // keeps torque_rate_max
  joints.torque_max = limits.motor_torque;
  joints.velocity_max = limits.velocity;
  joints.power_max = limits.power;
  joints.q_min = limits.position_min;
  joints.q_max = limits.position_max;
  const engine::CommandResult r = engine_->tighten_limits(joints, limits.coupling);
  if (!r) throw ScriptError(info.where.empty() ? info.file : info.where, "limits: " + r.reason);
  protocol_limits_ = limits;
  start();
  log_event(log::EventKind::Info, "protocol '" + info.name + "' (" + info.file + ")");
}

void EngineHost::wait_until(double t) {
  const bool stepped = !engine_->running();
  while (engine_->now() < t - 1e-9 && !cancelled()) {
    pulse();
    if (stepped) {
      engine_->run_until(std::min(t, engine_->now() + 1.0));
      if (wait_hook_) wait_hook_(0);
    } else {
      const double left = std::clamp(t - engine_->now(), 0.001, 0.05);
      if (wait_hook_)
        wait_hook_(left);
      else
        std::this_thread::sleep_for(std::chrono::duration<double>(left));
    }
    show_status(false);
  }
}

void EngineHost::begin_trial(const TrialSpec& trial) {
  writer_->begin_trial(trial_info(trial));
  push(
      "begin_trial",
      [&] { return engine_->begin_trial(trial.index, trial.name, trial.coupling, trial.duration); },
      trial.where);
  trial_open_ = true;
  coupling_target_ = trial.coupling;
  trial_index_ = trial.index;
  trial_name_ = trial.name;
  trial_duration_ = trial.duration;
  if (trial.feedback) feedback_->begin(trial);
  show_status(true);
}

void EngineHost::end_trial(TrialEnd how) {
  if (!trial_open_) return;
  trial_open_ = false;
  coupling_target_ = coupling::CouplingSettings{};
  feedback_->end();
  const engine::CommandResult r = engine_->end_trial(trial_index_);
  if (r.status == engine::CommandStatus::kQueueFull) {
    tick_or_sleep(0.01);
    (void)engine_->end_trial(trial_index_);
  }
  if (!engine_->wait_idle(options_.ramp_timeout))
    out() << "warning: trial '" << trial_name_ << "' did not ramp out within "
          << options_.ramp_timeout << " s\n";
  if (how != TrialEnd::Completed)
    log_event(log::EventKind::Info, "trial '" + trial_name_ + "' " + to_string(how));
  show_status(true);
}

engine::CommandResult EngineHost::set_coupling(const coupling::CouplingSettings& target,
                                               log::ParamSource source) {
  engine::CommandResult r;
  for (int attempt = 0; attempt < 200; ++attempt) {
    r = engine_->set_coupling(target, source);
    if (r.status != engine::CommandStatus::kQueueFull) break;
    tick_or_sleep(engine_->config().period());  // queue full: let the loop catch up
  }
  if (r) coupling_target_ = target;
  return r;
}

void EngineHost::begin_rest(double duration) {
  log_event(log::EventKind::Rest, "rest " + detail::format_number(duration) + " s (transparency)");
}

std::optional<std::string> EngineHost::prompt(const std::string& text, bool wait_for_operator) {
  log_event(log::EventKind::Prompt, text);
  if (!wait_for_operator) {
    log_event(log::EventKind::Answer, "(answered automatically: --yes)");
    return std::string();
  }
  const std::optional<std::string> answer = terminal_.ask(text, [this] {
    pulse();
    return !cancelled();
  });
  if (!answer || *answer == "abort") {
    log_event(log::EventKind::Answer, answer ? "abort" : "(no answer: input closed)");
    return std::nullopt;
  }
  log_event(log::EventKind::Answer, answer->empty() ? "(Enter)" : *answer);
  return answer;
}

void EngineHost::mark(const std::string& label) {
  push(
      "mark", [&] { return engine_->mark(label); }, "");
}

LiveState EngineHost::live_state() const {
  const engine::Snapshot s = engine_->snapshot();
  LiveState l;
  l.time = s.time;
  l.trial = s.trial != 0 ? s.trial_name : "";
  l.trial_time = s.trial != 0 ? s.trial_time : 0;
  for (int u = 0; u < engine::kExos; ++u) {
    const engine::ExoSnapshot& e = s.exo[u];
    UserLiveState& out = u == 0 ? l.a : l.b;
    out.gait = e.gait;
    for (int j = 0; j < 4; ++j) {
      const auto k = static_cast<std::size_t>(j);
      out.q[j] = e.q[k + 1];
      out.tau_int_rms[j] = e.tau_int_rms[k];
      out.coupling.joint.K[j] = e.coupling_k[k];
      out.coupling.joint.C[j] = e.coupling_c[k];
      out.coupling.joint.q0[j] = e.coupling_q0[k];
    }
    for (int a = 0; a < 2; ++a) {
      const auto k = static_cast<std::size_t>(a);
      out.coupling.task.K[a] = e.task_k[k];
      out.coupling.task.C[a] = e.task_c[k];
      out.coupling.task.r0[a] = e.task_r0[k];
    }
    out.heel_strikes = e.heel_strikes[0];
    out.dead_man = e.dead_man == engine::ButtonState::kAbsent    ? "none"
                   : e.dead_man == engine::ButtonState::kPressed ? "held"
                                                                 : "released";
    out.estop = engine::to_string(e.estop);
  }
  for (int k = 0; k < engine::kFaultKinds; ++k)
    if (s.faults >> k & 1u) l.faults.emplace_back(engine::kFaultTable[k].name);
  return l;
}

std::string EngineHost::display_url() const {
  return display_ && display_->running() ? display_->url() : std::string();
}

std::string EngineHost::status_line() const {
  return status_text(engine_->snapshot(), options_.planned_trials, trial_duration_);
}

void EngineHost::show_status(bool force) {
  if (engine_->started_up()) terminal_.show_status([this] { return status_line(); }, force);
}

void EngineHost::end_status_line() { terminal_.end_status_line(); }

}  // namespace exodyad::script
