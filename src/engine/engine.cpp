// Engine construction, start-up, the two ways of driving the loop, and the command API. The tick
// itself is in engine_tick.cpp.
#include "engine/engine.hpp"

#include <time.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "devices/bus_frames.hpp"
#include "engine/realtime.hpp"

namespace exodyad::engine {

namespace {

std::string percent(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f %%", v);
  return b;
}

StartupResult failure(std::string message) {
  StartupResult r;
  r.ok = false;
  r.message = std::move(message);
  return r;
}

CommandResult rejected(std::string why) { return {CommandStatus::kRejected, std::move(why)}; }

void sleep_ms(long ms) {
  timespec ts{0, ms * 1'000'000L};
  nanosleep(&ts, nullptr);
}

}  // namespace

std::unique_ptr<Engine> Engine::create(const DyadConfig& config,
                                       std::unique_ptr<BusBackend> backend, EngineOptions options) {
  config.validate();
  if (backend == nullptr) throw std::invalid_argument("engine: backend: none given");
  if (!backend->lockstep() && options.clock == ClockKind::kStepped && !options.custom_clock)
    throw std::invalid_argument(
        "dyad: clock: the stepped clock needs the simulated dyad (real drives run in real time)");
  if (options.custom_clock && options.custom_clock->period() != Nanos(config.period_ns()))
    throw std::invalid_argument("engine: custom_clock: its period differs from 1 / rate_hz");
  return std::unique_ptr<Engine>(new Engine(config, std::move(backend), std::move(options)));
}

Engine::Engine(const DyadConfig& config, std::unique_ptr<BusBackend> backend, EngineOptions options)
    : config_(config),
      options_(std::move(options)),
      supervisor_(config.supervisor),
      backend_(std::move(backend)),
      rms_(static_cast<std::size_t>(std::max(1L, std::lround(config.rate_hz)))) {
  tune_allocator();
  const Nanos period(config_.period_ns());
  if (options_.custom_clock) {
    clock_ = std::move(options_.custom_clock);
  } else if (options_.clock == ClockKind::kStepped) {
    clock_ = std::make_unique<SteppedClock>(period);
  } else {
    const auto wait = Nanos(
        std::llround(config_.realtime.pdo_wait_fraction * static_cast<double>(period.count())));
    clock_ = std::make_unique<RealClock>(period, wait);
  }
  for (int i = 0; i < kExos; ++i) {
    const ExoConfig& e = config_.exo[i];
    models_[i] = model::ExoModel::load(config_.urdf, e.model);
    model_data_[i] = std::make_unique<model::ModelData>(*models_[i]);
    estimators_[i] = std::make_unique<control::StateEstimator>(*models_[i], e.estimator);
    control::WeccConfig w = e.wecc;
    w.rotor_inertia = models_[i]->rotor_inertia();
    wecc_[i] = std::make_unique<control::Wecc>(w);
  }
  coupling_ = std::make_unique<coupling::Coupling>(config_.coupling_limits);
  log_ = std::make_unique<TickLog>(options_.writer, std::array<const model::ExoModel*, kExos>{
                                                        models_[0].get(), models_[1].get()});
}

Engine::~Engine() { stop(); }

void Engine::print(const std::string& line) {
  std::ostream& os = options_.out ? *options_.out : std::cout;
  os << line << '\n' << std::flush;
}

double Engine::session_time(Time t) const {
  return static_cast<double>(std::chrono::duration_cast<Nanos>(t - t0_).count()) * 1e-9;
}

double Engine::now() const { return published_time_.load(std::memory_order_acquire); }

// ---------------------------------------------------------------------------------------------
// Start-up.

StartupResult Engine::check_bus_load() {
  std::ostringstream os;
  os << "bus load at " << config_.rate_hz
     << " Hz (worst-case bit stuffing, heartbeats included; ceiling "
     << percent(config_.bus_load_ceiling) << "):";
  std::string refusal;
  for (const ExoConfig& e : config_.exo) {
    const devices::BusLoad load = devices::bus_load(e.hw, config_.rate_hz, e.bitrate);
    const bool imu_channel = e.hw.imu.present && e.hw.imu.separate_channel;
    struct Line {
      const char* what;
      const std::string* interface;
      double load;
    };
    const Line lines[] = {{"main (drives, sensors)", &e.hw.can_interface, load.main_percent},
                          {"IMU", &e.hw.imu_interface, load.imu_percent}};
    for (int c = 0; c < (imu_channel ? 2 : 1); ++c) {
      const Line& l = lines[c];
      os << "\n  exo " << e.hw.name << " " << l.what << " '"
         << *l.interface << "': " << percent(l.load) << " of " << e.bitrate / 1000 << " kbit/s";
      if (l.load > config_.bus_load_ceiling && refusal.empty())
        refusal = "bus load: exo " + e.hw.name + " " + l.what + " channel '" + *l.interface +
                  "' would carry " + percent(l.load) + " at " + std::to_string(config_.rate_hz) +
                  " Hz, above the ceiling of " + percent(config_.bus_load_ceiling) +
                  "; lower rate_hz, map the PDOs more compactly or move nodes to another channel";
    }
  }
  print(os.str());
  if (!refusal.empty()) return failure(refusal);
  return {};
}

StartupResult Engine::zero_strain_gauges() {
  std::uint32_t most = 0;
  bool zeroing[kExos] = {};
  for (int i = 0; i < kExos; ++i) {
    const devices::X2Config& hw = config_.exo[i].hw;
    if (!hw.strain_zeroing_at_start_up) {
      std::ostringstream os;
      os << "strain gauges of exo " << hw.name << ": not zeroed, offsets [raw] of "
         << hw.calibration_name << ":";
      for (const devices::StrainGaugeCalibration& g : hw.strain) os << ' ' << g.offset_raw;
      print(os.str());
      continue;
    }
    zeroing[i] = true;
    const auto cycles = static_cast<std::uint32_t>(
        std::max(1L, std::lround(config_.exo[i].hw.strain_zeroing_time * config_.rate_hz)));
    devices_[i]->start_strain_zeroing(cycles);
    most = std::max(most, cycles);
  }
  if (most == 0) return {};
  const std::uint64_t limit = most + static_cast<std::uint64_t>(2 * config_.rate_hz);
  supervisor_.begin_tick();
  for (std::uint64_t n = 0; n < limit; ++n) {
    const Time t = clock_->next_cycle();
    for (auto& d : devices_) d->sync(t);
    for (int i = 0; i < kExos; ++i) {
      const devices::X2Reading& r = devices_[i]->read(clock_->pdo_deadline(t), t);
      s_.reading[i] = r;
      supervisor_.check_reading(i, r);
      devices::X2Event e;
      while (devices_[i]->pop_event(e)) {
        supervisor_.check_device_event(i, e);
        log_->device_event(i, config_.exo[i].hw.name.c_str(), e, {session_time(t), -1, 0});
      }
    }
    for (auto& d : devices_) {
      d->set_torque({0, 0, 0, 0});
      d->write(t);
    }
    last_tick_ = t;
    if (supervisor_.latched_any() != 0) {
      const FaultRecord& f = supervisor_.new_faults().front();
      std::string m = "strain-gauge zeroing: exo " + config_.exo[f.exo < 0 ? 0 : f.exo].hw.name +
                      ": " + rule(f.kind).name + ": " + f.detail;
      supervisor_.clear();
      return failure(m);
    }
    bool done = true;
    for (int i = 0; i < kExos; ++i)
      done = done && (!zeroing[i] || devices_[i]->zeroing_state() == devices::ZeroingState::Done);
    if (done) {
      std::ostringstream os;
      os << "strain gauges zeroed (unloaded, averaged over " << most << " cycles):";
      for (int i = 0; i < kExos; ++i) {
        if (!zeroing[i]) continue;
        os << "\n  exo " << config_.exo[i].hw.name << " offsets [raw]";
        for (double o : devices_[i]->strain_offsets()) os << ' ' << o;
        if (const std::uint8_t m = devices_[i]->zeroing_constant_mask(); m != 0)
          for (int j = 0; j < devices::kJoints; ++j)
            if (m >> j & 1u)
              os << "\n  warning: exo " << config_.exo[i].hw.name << " " << devices::joint_name(j)
                 << " strain gauge did not change during zeroing (stuck?)";
      }
      print(os.str());
      return {};
    }
  }
  return failure("strain-gauge zeroing did not finish within " + std::to_string(limit) +
                 " cycles (strain-gauge PDOs missing?)");
}

StartupResult Engine::do_start_up() {
  if (started_up()) return {};
  if (clock_->stepped())
    print("clock: stepped (simulated time, ticks back to back; no real-time scheduling asked)");
  t0_ = clock_->now();
  last_tick_ = t0_;
  if (StartupResult r = check_bus_load(); !r) return r;

  if (std::string error = backend_->open(*clock_); !error.empty()) return failure(error);
  print("buses: " + backend_->describe());
  if (options_.probe != nullptr) options_.probe->after_buses_up(*this);

  for (int i = 0; i < kExos; ++i) {
    devices_[i] =
        std::make_unique<devices::X2Device>(config_.exo[i].hw, backend_->main(i), backend_->imu(i));
    if (options_.strain_node_settle)
      devices_[i]->request_strain_node_calibration(*options_.strain_node_settle);
  }
  devices::X2Device* both[] = {devices_[0].get(), devices_[1].get()};
  if (StartupResult r = devices::X2Device::start_up(both, *clock_); !r) return r;
  last_tick_ = clock_->now();
  print("nodes: every node of exo " + config_.exo[0].hw.name + " and exo " +
        config_.exo[1].hw.name + " answered and is configured; drives at Switched On");

  if (StartupResult r = zero_strain_gauges(); !r) return r;
  backend_->started_up();
  s_.time = session_time(last_tick_);
  published_time_.store(s_.time, std::memory_order_release);
  log_->event(log::make_event(log::EventKind::Info, s_.time, -1, 0,
                              "start-up done: drives at Switched On, zero torque, transparency "
                              "until torque is enabled"));
  print("holding in transparency: torque off until enabled");
  started_up_.store(true, std::memory_order_release);
  publish();
  return {};
}

StartupResult Engine::start_up() {
  if (started_up()) return {};
  if (clock_->stepped()) return do_start_up();
  startup_promise_.emplace();
  std::future<StartupResult> result = startup_promise_->get_future();
  start();
  return result.get();
}

// ---------------------------------------------------------------------------------------------
// Driving the loop.

void Engine::run_ticks(std::uint64_t n) {
  if (running()) throw std::logic_error("engine: run_ticks while the loop thread runs");
  if (!started_up()) throw std::logic_error("engine: run_ticks before start_up()");
  for (std::uint64_t k = 0; k < n; ++k) tick();
}

void Engine::run_until(double t) {
  if (running()) throw std::logic_error("engine: run_until while the loop thread runs");
  if (!started_up()) throw std::logic_error("engine: run_until before start_up()");
  while (s_.time < t && !cancelled()) tick();
}

void Engine::wait_until(double t) {
  if (!running()) {
    run_until(t);
    return;
  }
  while (now() < t && !cancelled() && running()) sleep_ms(1);
}

bool Engine::wait_idle(double timeout) {
  const double until = now() + timeout;
  for (;;) {
    bool idle;
    if (running()) {
      const Snapshot s = snapshot();
      idle = s.commands_applied + s.commands_rejected == commands_.pushed() &&
             !s.end_trial_pending && !s.aborting;
    } else {
      idle = commands_.empty() && !trial_.ending() && !session_end_.active();
    }
    if (idle) return true;
    if (now() >= until) return false;
    if (running()) {
      sleep_ms(1);
    } else if (started_up()) {
      tick();
    } else {
      return false;
    }
  }
}

void Engine::start() {
  if (clock_->stepped()) throw std::logic_error("engine: start() needs the real-time clock");
  if (thread_.joinable()) return;
  stop_requested_.store(false);
  running_.store(true, std::memory_order_release);
  thread_ = std::thread(&Engine::loop_main, this);
}

void Engine::loop_main() {
  grant_ = make_thread_real_time(config_.realtime);
  print(grant_.message);
  prefault_stack();
  if (!started_up()) {
    StartupResult r = do_start_up();
    const bool ok = r.ok;
    if (!ok) print("start-up failed: " + r.message);
    if (startup_promise_) startup_promise_->set_value(std::move(r));
    if (!ok) {
      running_.store(false, std::memory_order_release);
      return;
    }
  }
  while (!stop_requested_.load(std::memory_order_acquire)) tick();
  // What was queued before stop() comes first: a last change is applied (and logged as its
  // source's), not refused by the abort below when stop() fell within a tick.
  apply_commands();
  // Orderly end: ramp the coupling out, stop both exos, then let the drives' states settle.
  session_end_.begin("the session ends", /*orderly=*/true, torque_, *coupling_, *log_, stamp());
  const auto limit =
      static_cast<std::uint64_t>((config_.supervisor.abort_ramp_timeout + 0.5) * config_.rate_hz);
  for (std::uint64_t n = 0; n < limit && session_end_.active(); ++n) tick();
  for (int n = 0; n < 10; ++n) tick();
  running_.store(false, std::memory_order_release);
}

log::LoopTiming Engine::loop_timing() const {
  if (running()) throw std::logic_error("engine: loop_timing while the loop thread runs");
  const ClockStats& cs = clock_->stats();
  log::LoopTiming t;
  t.stepped = clock_->stepped();
  t.period_us = static_cast<double>(clock_->period().count()) * 1e-3;
  t.ticks = tick_time_.count();
  t.overruns = cs.overruns;
  t.skipped_periods = cs.skipped;
  t.sched_fifo = grant_.fifo;
  t.sched_priority = grant_.priority;
  t.memory_locked = grant_.memory_locked;
  t.real_time = t.stepped ? "real-time: not asked (stepped clock)" : grant_.message;
  if (!t.stepped) t.lateness = log::TimingDistribution::of(lateness_);
  t.compute = log::TimingDistribution::of(tick_time_);
  return t;
}

void Engine::stop() {
  if (!thread_.joinable()) return;
  stop_requested_.store(true, std::memory_order_release);
  thread_.join();
}

// ---------------------------------------------------------------------------------------------
// Commands (the producer side).

CommandResult Engine::push(const Command& c) {
  if (!commands_.push(c))
    return {CommandStatus::kQueueFull, "engine: command queue full (" +
                                           std::to_string(CommandQueue::capacity()) +
                                           " commands not yet applied); retry after a tick"};
  return {};
}

CommandResult Engine::set_coupling(const coupling::CouplingSettings& target,
                                   log::ParamSource source) {
  if (auto why = coupling::validate(target, config_.coupling_limits)) return rejected(*why);
  Command c;
  c.kind = CommandKind::kSetCoupling;
  c.coupling = target;
  c.source = source;
  return push(c);
}

CommandResult Engine::begin_trial(int index, std::string_view name,
                                  const coupling::CouplingSettings& target, double planned_duration,
                                  log::ParamSource source) {
  if (index < 1)
    return rejected("begin_trial: index must be >= 1 (got " + std::to_string(index) + ")");
  if (!(planned_duration > 0))
    return rejected("begin_trial: planned_duration must be > 0 s (infinity: open-ended)");
  if (auto why = coupling::validate(target, config_.coupling_limits)) return rejected(*why);
  Command c;
  c.kind = CommandKind::kBeginTrial;
  c.trial = index;
  c.coupling = target;
  c.source = source;
  c.duration = planned_duration;
  log::copy_text(c.text, name);
  return push(c);
}

CommandResult Engine::end_trial(int index) {
  Command c;
  c.kind = CommandKind::kEndTrial;
  c.trial = index;
  return push(c);
}

CommandResult Engine::mark(std::string_view label) {
  Command c;
  c.kind = CommandKind::kMark;
  log::copy_text(c.text, label);
  return push(c);
}

CommandResult Engine::log_event(log::EventKind kind, std::string_view text) {
  switch (kind) {
    case log::EventKind::Mark:
    case log::EventKind::Rest:
    case log::EventKind::Prompt:
    case log::EventKind::Answer:
    case log::EventKind::Info:
      break;
    default:
      return rejected(std::string("log_event: ") + log::to_string(kind) +
                      " events are the loop's own");
  }
  Command c;
  c.kind = CommandKind::kMark;
  c.event = kind;
  log::copy_text(c.text, text);
  return push(c);
}

namespace {
Command simple(CommandKind kind) {
  Command c;
  c.kind = kind;
  return c;
}
}  // namespace

CommandResult Engine::enable_torque() { return push(simple(CommandKind::kEnableTorque)); }
CommandResult Engine::disable_torque() { return push(simple(CommandKind::kDisableTorque)); }
CommandResult Engine::abort_session() { return push(simple(CommandKind::kAbort)); }
CommandResult Engine::clear_faults() { return push(simple(CommandKind::kClearFaults)); }

namespace {

// Names the first field of `next` that is looser than `now` ("" if none).
std::string loosened(const control::JointLimits& now, const control::JointLimits& next) {
  const struct {
    const char* name;
    const model::Vec4 control::JointLimits::*field;
    bool upper;
  } fields[] = {{"torque_max", &control::JointLimits::torque_max, true},
                {"torque_rate_max", &control::JointLimits::torque_rate_max, true},
                {"power_max", &control::JointLimits::power_max, true},
                {"velocity_max", &control::JointLimits::velocity_max, true},
                {"q_min", &control::JointLimits::q_min, false},
                {"q_max", &control::JointLimits::q_max, true}};
  for (const auto& f : fields)
    for (int j = 0; j < 4; ++j) {
      const double a = (now.*f.field)[j], b = (next.*f.field)[j];
      if (f.upper ? b > a : b < a)
        return std::string("joint limits: ") + f.name + "[" + std::to_string(j) +
               "]: " + std::to_string(b) + " would loosen " + std::to_string(a);
    }
  return {};
}

std::string loosened(const coupling::CouplingLimits& now, const coupling::CouplingLimits& next) {
  using L = coupling::CouplingLimits;
  const struct {
    const char* name;
    double L::*field;
    bool upper;
  } fields[] = {{"joint_k_max", &L::joint_k_max, true},
                {"joint_c_max", &L::joint_c_max, true},
                {"joint_q0_max", &L::joint_q0_max, true},
                {"task_k_max", &L::task_k_max, true},
                {"task_c_max", &L::task_c_max, true},
                {"task_r0_max", &L::task_r0_max, true},
                {"joint_k_min_competitive", &L::joint_k_min_competitive, false},
                {"joint_q0_max_competitive", &L::joint_q0_max_competitive, true},
                {"task_k_min_competitive", &L::task_k_min_competitive, false},
                {"task_r0_max_competitive", &L::task_r0_max_competitive, true},
                {"tank_capacity_max", &L::tank_capacity_max, true},
                {"fade_time_max", &L::fade_time_max, true}};
  for (const auto& f : fields) {
    const double a = now.*f.field, b = next.*f.field;
    if (f.upper ? b > a : b < a)
      return std::string("coupling limits: ") + f.name + ": " + std::to_string(b) +
             " would loosen " + std::to_string(a);
  }
  for (int k = 0; k < 5; ++k)
    if (next.torque_limit_a[k] > now.torque_limit_a[k] ||
        next.torque_limit_b[k] > now.torque_limit_b[k])
      return "coupling limits: torque_limit_a/b[" + std::to_string(k) + "] would loosen";
  return {};
}

}  // namespace

CommandResult Engine::tighten_limits(const control::JointLimits& joints,
                                     const coupling::CouplingLimits& coupling_limits) {
  if (running()) return rejected("tighten_limits: not while the loop thread runs");
  if (trial_.open() || trial_.ending() || !coupling_idle())
    return rejected("tighten_limits: only between trials with the coupling idle");
  try {
    joints.validate();
  } catch (const std::invalid_argument& e) {
    return rejected(std::string("tighten_limits: joint limits: ") + e.what());
  }
  if (auto why = coupling::validate(coupling_limits))
    return rejected("tighten_limits: coupling limits: " + *why);
  for (const ExoConfig& e : config_.exo)
    if (std::string why = loosened(e.wecc.limits, joints); !why.empty())
      return rejected("tighten_limits: exo " + e.hw.name + ": " + why);
  if (std::string why = loosened(config_.coupling_limits, coupling_limits); !why.empty())
    return rejected("tighten_limits: " + why);
  for (int i = 0; i < kExos; ++i) {
    config_.exo[i].wecc.limits = joints;
    control::WeccConfig w = config_.exo[i].wecc;
    w.rotor_inertia = models_[i]->rotor_inertia();
    wecc_[i] = std::make_unique<control::Wecc>(w);
  }
  config_.coupling_limits = coupling_limits;
  coupling_ = std::make_unique<coupling::Coupling>(coupling_limits);
  s_.coupling_out = coupling::CouplingOutput{};
  s_.coupling_active = false;
  return {};
}

const char* to_string(CommandKind kind) {
  switch (kind) {
    case CommandKind::kSetCoupling:
      return "set_coupling";
    case CommandKind::kBeginTrial:
      return "begin_trial";
    case CommandKind::kEndTrial:
      return "end_trial";
    case CommandKind::kMark:
      return "mark";
    case CommandKind::kEnableTorque:
      return "enable_torque";
    case CommandKind::kDisableTorque:
      return "disable_torque";
    case CommandKind::kAbort:
      return "abort";
    case CommandKind::kClearFaults:
      return "clear_faults";
  }
  return "?";
}

const char* to_string(TorqueState s) {
  switch (s) {
    case TorqueState::kDisabled:
      return "disabled";
    case TorqueState::kEnabling:
      return "enabling";
    case TorqueState::kEnabled:
      return "enabled";
    case TorqueState::kStopped:
      return "stopped";
  }
  return "?";
}

const char* to_string(ButtonState s) {
  switch (s) {
    case ButtonState::kAbsent:
      return "none";
    case ButtonState::kReleased:
      return "released";
    case ButtonState::kPressed:
      return "pressed";
  }
  return "?";
}

}  // namespace exodyad::engine
