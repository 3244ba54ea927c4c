// The tick: its stages in the order engine.hpp states (docs/architecture.md, The tick), each a
// function of its own below, in that order. Everything here runs on the loop thread, allocates
// nothing, throws nothing and formats text only into fixed buffers.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "engine/engine.hpp"

namespace exodyad::engine {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double us_since(can::Clock::time_point t) {
  return std::chrono::duration<double, std::micro>(can::Clock::now() - t).count();
}

bool gains_zero(const coupling::Gains& g) {
  return g.joint.K.isZero() && g.joint.C.isZero() && g.task.K.isZero() && g.task.C.isZero();
}

template <std::size_t N, typename V>
void copy_to(std::array<double, N>& dst, const V& src) {
  for (std::size_t k = 0; k < N; ++k) dst[k] = src[static_cast<Eigen::Index>(k)];
}

}  // namespace

void Engine::tick() {
  begin_tick();
  between_ticks();
  sync();
  collect();
  estimate();
  couple();
  control();
  supervise();
  write();
  log();
  publish();
}

// ---------------------------------------------------------------------------------------------
// The stages.

void Engine::begin_tick() {
  const Time t = clock_->next_cycle();
  tick_wall_ = can::Clock::now();
  if (!clock_->stepped())
    lateness_.add(std::chrono::duration<double, std::micro>(clock_->stats().lateness).count());
  s_.dt = std::chrono::duration<double>(t - last_tick_).count();
  last_tick_ = t;
  s_.start = t;
  ++s_.tick;
  s_.time = session_time(t);
  supervisor_.begin_tick(s_.time);
}

void Engine::between_ticks() {
  apply_commands();
  if (abort_requested_.exchange(false))
    session_end_.begin("abort requested", false, torque_, *coupling_, *log_, stamp());
  if (safe_stop_requested_.exchange(false))
    supervisor_.raise(FaultKind::kOperatorStop, kBothExos, "safe stop requested");
  if (transparency_requested_.exchange(false)) {
    if (trial_.open() && !trial_.ending()) {
      end_trial_now(log::ParamSource::Operator);
    } else {
      log_->coupling_change(coupling_->target(), coupling::CouplingSettings{},
                            log::ParamSource::Operator, stamp());
      coupling_->set_validated_target(coupling::CouplingSettings{});
    }
  }
  // The trial's planned end, kept by the loop whatever the script thread does (the script's own
  // end_trial normally arrives in this same tick, before this check).
  if (trial_.planned_end_passed(s_.time, s_.dt)) end_trial_now(log::ParamSource::Protocol);
}

// sync: SYNC on every bus.
void Engine::sync() {
  for (auto& d : devices_) d->sync(s_.start);
  sync_us_ = us_since(tick_wall_);
}

// collect: the PDOs; the devices' events (from the last write and this read); the input checks.
void Engine::collect() {
  const can::Clock::time_point deadline = clock_->pdo_deadline(s_.start);
  for (int i = 0; i < kExos; ++i) {
    s_.reading[i] = devices_[i]->read(deadline, s_.start);
    if (options_.probe != nullptr) options_.probe->after_read(i, s_.reading[i]);
  }
  for (int i = 0; i < kExos; ++i) {
    devices::X2Event e;
    while (devices_[i]->pop_event(e)) {
      supervisor_.check_device_event(i, e);
      log_->device_event(i, config_.exo[i].hw.name.c_str(), e, stamp());
    }
    const devices::X2Reading& r = s_.reading[i];
    supervisor_.check_reading(i, r);
    const bool armed = torque_.on(i) && !supervisor_.exo_stopped(i);
    supervisor_.check_handle(i, r, armed);
    supervisor_.check_strain_gauges(i, r);
    supervisor_.check_joint_state(i, r, config_.exo[i].wecc.limits, s_.command[i], armed);
  }
  supervisor_.check_overruns(clock_->stats());
  if (log::SessionWriter* w = options_.writer; w != nullptr && (w->failed() || w->overflowed()))
    supervisor_.raise(FaultKind::kLogFailure, kBothExos, "%s",
                      w->failed() ? "the session writer failed" : "the log ring overflowed");
}

// estimate: per exo; then the torque states follow the drives.
void Engine::estimate() {
  for (int i = 0; i < kExos; ++i) {
    measure(i);
    supervisor_.check_tilt(i, s_.state[i], torque_.on(i) && !supervisor_.exo_stopped(i));
  }
  rms_.advance();
  update_torque_states();
}

// couple: the desired interaction torques of both exos from both states.
void Engine::couple() {
  for (auto& in : s_.coupling_in) in.swing_valid = false;
  const bool active = torque_.both_enabled() && s_.reading[0].all_operation_enabled &&
                      s_.reading[1].all_operation_enabled && !supervisor_.coupling_dropped();
  if (active && !s_.coupling_active) coupling_->reset();  // ramps in from zero gains
  s_.coupling_active = active;
  if (!active) {
    s_.coupling_out = coupling::CouplingOutput{};
    // Zero, or a level-1 drop fading out (never computed from the partner any more).
    for (int i = 0; i < kExos; ++i) s_.desired[i] = supervisor_.drop_torque(i, s_.dt);
    return;
  }
  for (int i = 0; i < kExos; ++i) {
    coupling::CouplingInput& in = s_.coupling_in[i];
    in.q = s_.state[i].q;
    in.qd = s_.state[i].qd;
    in.gait = s_.state[i].gait;
  }
  if (const auto stance = coupling_->task_stance(s_.coupling_in[0].gait, s_.coupling_in[1].gait)) {
    for (int i = 0; i < kExos; ++i) {
      coupling::CouplingInput& in = s_.coupling_in[i];
      model::swing_ankle(*models_[i], *model_data_[i], *stance, in.q, in.qd, in.swing);
      in.swing_valid = true;
      in.swing_stance = *stance;
    }
  }
  coupling_->step(s_.coupling_in[0], s_.coupling_in[1], s_.dt, s_.coupling_out);
  supervisor_.check_coupling(s_.coupling_out);
  supervisor_.check_interaction(s_.coupling_out, config_.coupling_limits);
  s_.desired[0] = s_.coupling_out.tau_a;
  s_.desired[1] = s_.coupling_out.tau_b;
  if (supervisor_.coupling_dropped())
    for (int i = 0; i < kExos; ++i) s_.desired[i] = supervisor_.drop_torque(i, s_.dt);
}

// control: WECC per exo.
void Engine::control() {
  for (int i = 0; i < kExos; ++i) render(i);
}

// supervise: the reaction to anything raised in this tick, applied to this tick's commands;
// the end of an abort's ramp; what a stopped exo is commanded.
void Engine::supervise() {
  react_to_faults();
  if (session_end_.due(s_.time, coupling_idle(), config_.supervisor.abort_ramp_timeout)) {
    for (int i = 0; i < kExos; ++i)
      if (torque_.on(i)) stop_exo(i);
    session_end_.finish(*log_, stamp());
  }
  for (int i = 0; i < kExos; ++i) {
    if (torque_.stopped(i) || supervisor_.exo_stopped(i))
      command_stopped(i);
    else if (!rendering(i))
      s_.command[i].setZero();
  }
}

// write: the target torques.
void Engine::write() {
  for (int i = 0; i < kExos; ++i) {
    const model::Vec4& c = s_.command[i];
    devices_[i]->set_torque({c[0], c[1], c[2], c[3]});
    devices_[i]->write(s_.start);
    wecc_[i]->commit(c);  // the next solve's rate box is centred on what was sent
  }
}

// log: one row per exo, then this tick's trial end (after the trial's last rows).
void Engine::log() {
  for (int i = 0; i < kExos; ++i) log_->fill_row(i, s_, trial_.index());
  log_->push_rows(s_, clock_->stepped(), options_.stepped_log_backlog);
  if (trial_.ending() && coupling_idle()) finish_trial();
}

// publish: the snapshot (seqlock: never blocks).
void Engine::publish() {
  Snapshot s;
  s.version = static_cast<std::uint64_t>(s_.tick + 1);
  s.tick = s_.tick;
  s.time = s_.time;
  s.trial = trial_.index();
  std::memcpy(s.trial_name, trial_.name(), sizeof s.trial_name);
  s.trial_time = trial_.open() ? s_.time - trial_.start() : 0;
  s.started_up = started_up();
  s.torque_enabled = torque_.both_enabled();
  s.coupling_active = s_.coupling_active;
  s.coupling_ramping = s_.coupling_active && s_.coupling_out.ramping;
  s.coupling_idle = coupling_idle();
  s.end_trial_pending = trial_.ending();
  s.aborting = session_end_.active();
  s.commands_applied = handler_.applied();
  s.commands_rejected = handler_.rejected();
  std::snprintf(s.last_refusal, sizeof s.last_refusal, "%s", handler_.last_refusal());
  s.level = supervisor_.level();
  s.faults = supervisor_.latched_any();
  s.total_faults = supervisor_.total_faults();
  const ClockStats& cs = clock_->stats();
  s.late_ticks = cs.late;
  s.overruns = cs.overruns;
  s.skipped_periods = cs.skipped;
  s.log_failed = options_.writer != nullptr && options_.writer->failed();
  s.rows_pushed = log_->rows_pushed();
  s.events_pushed = log_->events_pushed();
  s.log_dropped = log_->dropped();
  s.tick_us = s_.tick >= 0 ? us_since(tick_wall_) : 0;
  if (s_.tick >= 0) tick_time_.add(s.tick_us);  // not start-up's publication
  s.sync_us = s_.tick >= 0 ? sync_us_ : 0;
  for (int i = 0; i < kExos; ++i) {
    ExoSnapshot& x = s.exo[i];
    const control::ExoState& st = s_.state[i];
    x.gait = st.gait;
    copy_to(x.q, st.q);
    copy_to(x.qd, st.qd);
    copy_to(x.tau_int, st.tau_int);
    copy_to(x.tau_int_desired, s_.desired[i]);
    for (int j = 0; j < 4; ++j) x.tau_int_rms[j] = rms_.rms(i, j);
    copy_to(x.motor_torque, s_.command[i]);
    const coupling::ChannelReport& ch = s_.coupling_out.channel[i];
    copy_to(x.coupling_k, ch.applied.joint.K);
    copy_to(x.coupling_c, ch.applied.joint.C);
    copy_to(x.coupling_q0, ch.applied.joint.q0);
    copy_to(x.task_k, ch.applied.task.K);
    copy_to(x.task_c, ch.applied.task.C);
    copy_to(x.task_r0, ch.applied.task.r0);
    const control::WeccOutput& w = s_.wecc[i];
    x.wecc_status = static_cast<std::uint8_t>(w.status);
    x.wecc_iterations = static_cast<std::uint16_t>(std::clamp(w.iterations, 0, 65535));
    x.wecc_feasible = w.feasible;
    x.wecc_fallback = w.fallback;
    x.active_limits = w.active_limits;
    x.heel_strikes = heel_strikes_[i];
    x.drive_state = s_.reading[i].drive_state;
    x.torque = torque_.state(i);
    x.stopped = supervisor_.exo_stopped(i);
    x.state_held = s_.held[i];
    x.missing_mask = s_.reading[i].missing_mask;
    x.missing_total = s_.reading[i].missing_total;
    x.held_ticks = held_ticks_[i];
    x.faults = supervisor_.latched(i);
    const devices::HandleConfig& handle = config_.exo[i].hw.handle;
    const auto button = [&](int configured, bool pressed) {
      if (!handle.present || configured < 0) return ButtonState::kAbsent;
      return pressed ? ButtonState::kPressed : ButtonState::kReleased;
    };
    x.dead_man = button(handle.dead_man_button, s_.reading[i].dead_man_held);
    x.estop = button(handle.estop_button, s_.reading[i].estop_pressed);
  }
  snapshot_.store(s);
  published_time_.store(s_.time, std::memory_order_release);
}

// ---------------------------------------------------------------------------------------------
// Parts of the stages.

void Engine::apply_commands() {
  Command c;
  CommandEffects effects;
  CommandTargets targets = command_targets();
  // A pending trial end is a barrier: what was queued after it waits until it completed.
  while (!trial_.ending() && commands_.pop(c)) handler_.apply(c, s_, targets, effects);
  carry_out(effects);
}

CommandTargets Engine::command_targets() {
  return {trial_,
          torque_,
          *coupling_,
          supervisor_,
          session_end_,
          *log_,
          {config_.exo[0].hw.name.c_str(), config_.exo[1].hw.name.c_str()}};
}

void Engine::carry_out(const CommandEffects& effects) {
  for (int i = 0; i < kExos; ++i) {
    if (effects.disable_drives[i]) devices_[i]->disable(last_tick_);
    if (effects.fault_reset[i]) devices_[i]->fault_reset(last_tick_);
    if (effects.reset_wecc[i]) wecc_[i]->reset();
  }
}

void Engine::measure(int i) {
  using namespace devices;
  const X2Reading& r = s_.reading[i];
  control::ExoMeasurement& m = s_.measurement[i];
  bool held = false;
  for (int j = 0; j < kJoints; ++j) {
    const bool pos = r.fresh(kSlotDrivePosition + j);
    const bool strain = r.fresh(kSlotStrain + j);
    m.q_joint[j] = pos ? r.q[j] : kNaN;
    m.qd_joint[j] = pos ? r.qd[j] : kNaN;
    m.tau_strain[j] = strain ? r.tau_strain[j] : kNaN;
    m.tau_motor[j] = r.tau_motor[j];
    held = held || !pos || !strain;
  }
  for (int f = 0; f < kFeet; ++f) m.foot_force[f] = r.fresh(kSlotFoot + f) ? r.foot_force[f] : kNaN;
  if (r.fresh(kSlotImu)) {
    const auto& qw = r.imu_quaternion_wxyz;
    m.imu_orientation = Eigen::Quaterniond(qw[0], qw[1], qw[2], qw[3]);
    m.imu_gyro = Eigen::Vector3d(r.imu_gyro[0], r.imu_gyro[1], r.imu_gyro[2]);
  } else {
    m.imu_orientation = Eigen::Quaterniond(kNaN, kNaN, kNaN, kNaN);  // the pitch is held
    m.imu_gyro.setConstant(kNaN);
  }
  control::ExoState& s = s_.state[i];
  // A measurement with a value missing is skipped by the estimator, whose next step spans it.
  estimators_[i]->step(m, s_.dt, s);
  s_.held[i] = held;
  if (held) ++held_ticks_[i];
  supervisor_.check_estimate(i, s);
  if (s.gait.heel_strike && !held)
    ++heel_strikes_[i][s.gait.heel_strike_leg == model::Leg::Left ? 0 : 1];
  rms_.add(i, s.tau_int.tail<4>());
}

void Engine::update_torque_states() {
  for (int i = 0; i < kExos; ++i) {
    const TorqueStates::Step step =
        torque_.update(i, s_.reading[i], s_.time, config_.supervisor.enable_timeout);
    if (step.ask_drives) devices_[i]->enable(last_tick_);
    if (step.enabled) {
      wecc_[i]->reset();  // the rate limit starts from zero torque
      char text[64];
      std::snprintf(text, sizeof text, "exo %s: torque enabled", config_.exo[i].hw.name.c_str());
      log_->event(log::EventKind::Info, stamp(), text);
    }
    if (step.timed_out)
      supervisor_.raise(FaultKind::kEnableTimeout, i,
                        "drives not in Operation Enabled %.3g s after enable_torque",
                        config_.supervisor.enable_timeout);
  }
}

void Engine::render(int i) {
  if (!rendering(i)) {
    s_.wecc[i] = control::WeccOutput{};
    s_.command[i].setZero();
    return;
  }
  wecc_[i]->solve(s_.state[i], s_.desired[i], s_.dt, s_.wecc[i]);
  if (options_.probe != nullptr) options_.probe->after_solve(i, s_.wecc[i]);
  supervisor_.check_wecc(i, s_.wecc[i]);
  s_.command[i] = s_.wecc[i].motor_torque;
}

void Engine::react_to_faults() {
  // The commands about to be written, against the limits, independently of WECC.
  const auto check_commands = [&] {
    for (int i = 0; i < kExos; ++i)
      if (rendering(i))
        supervisor_.check_command(i, s_.command[i], wecc_[i]->committed(), s_.state[i].qd.tail<4>(),
                                  config_.exo[i].wecc.limits, s_.dt);
  };
  std::size_t logged = 0;
  const auto log_faults = [&] {
    const auto faults = supervisor_.new_faults();
    for (; logged < faults.size(); ++logged) {
      const FaultRecord& f = faults[logged];
      char text[192];
      std::snprintf(text, sizeof text, "%s: %s", rule(f.kind).name, f.detail);
      log_->event(log::EventKind::Fault, stamp(), text, f.exo);
    }
  };
  check_commands();
  log_faults();

  if (supervisor_.escalated()) {
    // Decoupled in this tick: the coupling is gone (no setpoint of before the fault is reused),
    // and any coupling torque already rendered this tick is rendered again without it (zero, or
    // the first step of a level-1 fade; only when the fault came from the coupling's or WECC's
    // output, after the coupling).
    log_->coupling_change(coupling_->target(), coupling::CouplingSettings{}, log::ParamSource::None,
                          stamp());
    coupling_->set_validated_target(coupling::CouplingSettings{});
    coupling_->reset();
    s_.coupling_active = false;
    s_.coupling_out = coupling::CouplingOutput{};
    bool rerendered = false;
    for (int i = 0; i < kExos; ++i) {
      const model::Vec5 d = supervisor_.drop_torque(i, s_.dt);
      if (s_.desired[i] == d) continue;
      s_.desired[i] = d;
      if (rendering(i)) {
        render(i);
        rerendered = true;
      }
    }
    if (rerendered) {
      check_commands();
      log_faults();
    }
    for (int i = 0; i < kExos; ++i)
      if (supervisor_.exo_stopped(i)) stop_exo(i);
  }
  supervisor_.note_rendered(s_.desired[0], s_.desired[1]);
  if (!supervisor_.escalated()) return;
  char text[192];
  const Reaction level = supervisor_.level();
  int n =
      std::snprintf(text, sizeof text, "level %d (%s):", static_cast<int>(level), to_string(level));
  for (int i = 0; i < kExos && n > 0 && n < static_cast<int>(sizeof text); ++i)
    n += std::snprintf(text + n, sizeof text - n, "%s exo %s %s", i == 0 ? "" : ",",
                       config_.exo[i].hw.name.c_str(),
                       supervisor_.exo_stopped(i)  ? "stopped"
                       : supervisor_.drop_fading() ? "decoupled (coupling fading out, transparency)"
                                                   : "decoupled (transparency)");
  log_->event(log::EventKind::SafetyReaction, stamp(), text);
}

void Engine::stop_exo(int i) {
  if (torque_.stopped(i)) return;
  const bool orderly = session_end_.orderly();
  torque_.stop(i);
  wecc_[i]->reset();
  if (config_.supervisor.stop_mode == StopMode::kZeroTorque) devices_[i]->disable(last_tick_);
  char text[96];
  std::snprintf(text, sizeof text, orderly ? "exo %s torque off (%s)" : "exo %s stopped (%s)",
                config_.exo[i].hw.name.c_str(), to_string(config_.supervisor.stop_mode));
  log_->event(orderly ? log::EventKind::Info : log::EventKind::SafetyReaction, stamp(), text, i);
}

void Engine::command_stopped(int i) {
  if (config_.supervisor.stop_mode == StopMode::kZeroTorque) {
    s_.command[i].setZero();
    return;
  }
  const devices::X2Reading& r = s_.reading[i];
  const control::JointLimits& lim = config_.exo[i].wecc.limits;
  for (int j = 0; j < devices::kJoints; ++j) {
    const double qd =
        r.fresh(devices::kSlotDrivePosition + j) && std::isfinite(r.qd[j]) ? r.qd[j] : 0;
    const double m = lim.torque_max[j];
    s_.command[i][j] = std::clamp(-config_.supervisor.stop_damping * qd, -m, m);
  }
}

void Engine::end_trial_now(log::ParamSource source) {
  log_->coupling_change(coupling_->target(), coupling::CouplingSettings{}, source, stamp());
  coupling_->set_validated_target(coupling::CouplingSettings{});
  trial_.request_end();
}

void Engine::finish_trial() {
  char text[192];
  std::snprintf(
      text, sizeof text,
      "trial %d: PDO slot-ticks missing A %llu, B %llu; estimates held A %llu, B %llu "
      "ticks in total",
      trial_.index(),
      static_cast<unsigned long long>(trial_.missing_since_start(0, s_.reading[0].missing_total)),
      static_cast<unsigned long long>(trial_.missing_since_start(1, s_.reading[1].missing_total)),
      static_cast<unsigned long long>(held_ticks_[0]),
      static_cast<unsigned long long>(held_ticks_[1]));
  log_->event(log::EventKind::Info, stamp(), text);
  log_->event(log::EventKind::TrialEnd, stamp(), trial_.name());
  trial_.finish();
}

bool Engine::rendering(int exo) const {
  return torque_.enabled(exo) && s_.reading[exo].all_operation_enabled &&
         !supervisor_.exo_stopped(exo);
}

bool Engine::coupling_idle() const {
  if (!s_.coupling_active) return true;
  return !s_.coupling_out.ramping && gains_zero(s_.coupling_out.channel[0].applied) &&
         gains_zero(s_.coupling_out.channel[1].applied);
}

}  // namespace exodyad::engine
