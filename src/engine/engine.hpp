#pragma once
// The engine: one real-time loop for both exoskeletons (docs/architecture.md, The tick).
//
// tick() (engine_tick.cpp) calls its stages in exactly this order, one call each:
//   begin_tick     the clock gives the tick's time and dt; the supervisor starts its tick;
//   between_ticks  the queued commands, the asynchronous requests (abort, safe stop, back to
//                  transparency), the end of a trial whose planned duration has passed;
//   sync           SYNC on every bus;
//   collect        the synchronous PDOs of both exos (until all arrived or the clock's deadline;
//                  lockstep: drain), the devices' events, the input checks;
//   estimate       per exo (a PDO that did not arrive is never used silently: the estimator is
//                  given a NaN for it, holds its last state and says so); the torque states;
//   couple         desired interaction torques of both exos from both states (same tick, same
//                  time base), with the swing-ankle kinematics the task space needs;
//   control        WECC per exo that renders;
//   supervise      the output checks and the reaction (supervisor.hpp: the input checks ran as
//                  soon as their inputs existed, so a fault in this tick's data decouples both
//                  exos in this very tick);
//   write          the target torques (RPDO);
//   log            one row per exo (and the tick's events) into the session writer's rings;
//   publish        a snapshot (seqlock: never blocks the tick).
// Commands from the script thread enter through a bounded SPSC queue and are applied between
// ticks. After start-up nothing on the tick path allocates (tests/engine counts it).
//
// The buses come from a BusBackend the caller chooses and hands over (src/backends: the
// simulated dyad or SocketCAN); the engine never knows which one it drives.
//
// Two ways to drive it, one tick code:
//   stepped (EngineOptions::clock = kStepped, the simulator's --fast): run_until(t) runs ticks
//     back to back in the caller's thread until engine time >= t; deterministic; only a
//     lockstep backend (BusBackend::lockstep()) can be stepped;
//   real time (kRealTime): start_up() / start() launch the loop thread (SCHED_FIFO and mlockall
//     where permitted, reported), which paces the ticks with the RealClock; stop() ends it.
//
// Typical use (what the script layer's EngineHost does):
//   auto engine = Engine::create(config, backends::make_simulated_backend(config, simulator),
//                                {.clock = ClockKind::kStepped, .writer = w.get()});
//   if (auto r = engine->start_up(); !r) fail(r.message);   // drives at Switched On
//   engine->enable_torque();                                 // explicit
//   writer->begin_trial(info);                               // log registration first
//   engine->begin_trial(info.index, info.name, settings);
//   engine->wait_until(engine->now() + duration);
//   engine->end_trial();  engine->wait_idle(10);            // ramped out, TrialEnd written
#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <future>
#include <iosfwd>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "control/state_estimator.hpp"
#include "control/wecc.hpp"
#include "coupling/coupling.hpp"
#include "devices/x2_device.hpp"
#include "engine/bus_backend.hpp"
#include "engine/clock.hpp"
#include "engine/command_handler.hpp"
#include "engine/commands.hpp"
#include "engine/dyad_config.hpp"
#include "engine/realtime.hpp"
#include "engine/rms_window.hpp"
#include "engine/session_end.hpp"
#include "engine/snapshot.hpp"
#include "engine/supervisor.hpp"
#include "engine/tick_log.hpp"
#include "engine/tick_state.hpp"
#include "engine/torque_states.hpp"
#include "engine/trial_book.hpp"
#include "log/loop_timing.hpp"
#include "log/session_writer.hpp"
#include "model/model.hpp"

namespace exodyad::engine {

using devices::StartupResult;

enum class ClockKind : std::uint8_t { kStepped, kRealTime };

class Engine;

// Fault-injection hooks (the tests'), called on the loop thread. They carry no production data:
// what the simulated users see goes to the simulator through its own mailbox (src/sim).
class TickProbe {
 public:
  virtual ~TickProbe() = default;
  // Start-up: the buses are up, no node is configured yet (fault injection before boot).
  virtual void after_buses_up(Engine& /*engine*/) {}
  // After the tick's PDOs were collected and decoded, before any check or estimate: fault
  // injection (a NaN in a reading). No allocation allowed here.
  virtual void after_read(int /*exo*/, devices::X2Reading& /*reading*/) {}
  // After an exo's WECC solve, before its output is checked: fault injection (a NaN in the
  // command). No allocation allowed here.
  virtual void after_solve(int /*exo*/, control::WeccOutput& /*out*/) {}
};

struct EngineOptions {
  ClockKind clock = ClockKind::kStepped;
  // Replaces the clock chosen by `clock` (tests). Its period must be the configuration's.
  std::unique_ptr<EngineClock> custom_clock;
  // Where the rows and events go; not owned, must outlive the engine. nullptr: no log.
  log::SessionWriter* writer = nullptr;
  // Start-up messages (bus load, nodes, zeroing, real-time grant); nullptr: std::cout.
  std::ostream* out = nullptr;
  // Stepped mode only: when this many rows are pushed but not yet written, the tick waits for
  // the writer (there is no deadline to miss), so a fast simulation never overflows the ring.
  // Must be below the writer's row capacity (8192 by default).
  std::size_t stepped_log_backlog = 2048;
  TickProbe* probe = nullptr;
  // `exodyad calibrate strain`: the strain-gauge nodes' internal calibration at the end of their
  // configuration, then this long for their values to settle (X2Device::
  // request_strain_node_calibration); nullopt: none.
  std::optional<std::chrono::milliseconds> strain_node_settle;
};

enum class CommandStatus : std::uint8_t {
  kQueued,     // applied at the next tick boundary
  kQueueFull,  // not queued: the loop has not caught up (retry later)
  kRejected,   // not queued: invalid (reason says why)
};

struct CommandResult {
  CommandStatus status = CommandStatus::kQueued;
  std::string reason;  // empty when queued
  explicit operator bool() const { return status == CommandStatus::kQueued; }
};

class Engine {
 public:
  // Validates the configuration (std::invalid_argument naming the field; the stepped clock needs
  // a lockstep backend), loads the models (model::ModelError), builds estimators, WECC and the
  // coupling, tunes the allocator. The engine owns `backend` and opens it in start_up(); no bus
  // is touched before.
  static std::unique_ptr<Engine> create(const DyadConfig& config,
                                        std::unique_ptr<BusBackend> backend,
                                        EngineOptions options = {});
  ~Engine();  // stop()
  Engine(const Engine&) = delete;
  Engine& operator=(const Engine&) = delete;

  const DyadConfig& config() const { return config_; }
  bool stepped() const { return clock_->stepped(); }

  // ---- start-up (blocking) ----
  // Prints the bus load of every channel at the rate and refuses a layout above the ceiling;
  // brings up the buses; boots and configures every node (SDO), naming any that does not
  // answer; zeroes the strain gauges (unloaded, averaged over strain_zeroing_time); then holds
  // in transparency with the drives at Switched On and zero torque until enable_torque().
  // Stepped: runs in the caller's thread. Real time: launches the loop thread (start()), which
  // does the start-up and then keeps ticking; returns its result. Failures are return values.
  StartupResult start_up();
  bool started_up() const { return started_up_.load(std::memory_order_acquire); }

  // ---- stepped mode (caller's thread; not while the loop thread runs) ----
  void run_until(double t);         // ticks until now() >= t (returns early when cancelled)
  void run_ticks(std::uint64_t n);  // exactly n ticks

  // ---- real-time mode ----
  void start();  // launches the loop thread (start-up first if not done); idempotent
  // Applies what was queued before it, then ramps the coupling down and stops both exos (bounded
  // by supervisor.abort_ramp_timeout), then ends the loop thread. Idempotent. Afterwards the
  // drives' heartbeat consumers stop them should anything still be enabled.
  void stop();
  bool running() const { return running_.load(std::memory_order_acquire); }
  bool stop_requested() const { return stop_requested_.load(std::memory_order_acquire); }

  // ---- either mode ----
  double now() const;  // s since the session started, engine clock (the last tick's time)
  // Stepped: run_until(t). Real time: sleeps until the loop reached t. Returns early when
  // cancelled() or the loop stopped.
  void wait_until(double t);
  // Until every command queued so far was applied, a pending trial end has completed and an
  // abort's ramp-down is done; at most `timeout` s of engine time. False on timeout.
  bool wait_idle(double timeout);

  // ---- commands (one producer thread: the script thread) ----
  CommandResult set_coupling(const coupling::CouplingSettings& target,
                             log::ParamSource source = log::ParamSource::Protocol);
  // The trial's rows carry `index` (register log::TrialInfo with SessionWriter::begin_trial
  // first); its coupling target ramps in. Refused while a trial is running. The engine itself
  // ends the trial at the first tick after `planned_duration` s (as end_trial() would), so a
  // script thread that does not come back cannot keep the coupling on; infinity: open-ended.
  CommandResult begin_trial(int index, std::string_view name,
                            const coupling::CouplingSettings& target,
                            double planned_duration = std::numeric_limits<double>::infinity(),
                            log::ParamSource source = log::ParamSource::Protocol);
  // The coupling ramps to none, then the trial ends (TrialEnd after its last row). `index`: the
  // trial meant (0: whichever runs); one the engine already ended at its planned time is no
  // error.
  CommandResult end_trial(int index = 0);
  CommandResult mark(std::string_view label);
  // An event the script thread writes into the log (a rest, a prompt and its answer, an error
  // of the protocol): kind Mark, Rest, Prompt, Answer or Info; the loop's own kinds (trial
  // boundaries, parameter changes, faults, reactions) are rejected.
  CommandResult log_event(log::EventKind kind, std::string_view text);
  CommandResult enable_torque();
  CommandResult disable_torque();
  CommandResult abort_session();  // ramp down, then safe stop of both exos
  CommandResult clear_faults();   // explicit recovery (refused while a fault condition holds)
  // Commands queued so far: the loop has taken them all once the snapshot's commands_applied +
  // commands_rejected reach it.
  std::uint64_t commands_pushed() const { return commands_.pushed(); }

  // ---- limits (not while the loop thread runs: before start_up() in real-time mode) ----
  // The protocol's effective limits (the hardware's, tightened by the protocol): WECC's joint
  // limits of both exos and the coupling's limits. Refused (with the field named) if any value
  // would loosen the current one, while a trial runs or the coupling is not idle. Rebuilds WECC
  // and the coupling (allocates: never during a tick).
  CommandResult tighten_limits(const control::JointLimits& joints,
                               const coupling::CouplingLimits& coupling_limits);

  // ---- any thread, async-signal-safe ----
  // Ctrl-C: waits end early (the protocol ends), and the loop itself ramps an open trial out
  // (request_transparency()), whether or not the script thread comes back to end it.
  void cancel() {
    cancelled_.store(true);
    request_transparency();
  }
  bool cancelled() const { return cancelled_.load(); }
  // At the next tick the coupling target becomes none (ramped out, logged with source operator)
  // and an open trial ends as end_trial() would: the loop's own way back to transparency.
  void request_transparency() { transparency_requested_.store(true); }
  void request_abort() { abort_requested_.store(true); }          // as abort_session(), not queued
  void request_safe_stop() { safe_stop_requested_.store(true); }  // level-3 stop next tick

  // ---- live state (any thread) ----
  Snapshot snapshot() const { return snapshot_.load(); }
  std::uint64_t heel_strikes_of_a() const { return snapshot().exo[0].heel_strikes[0]; }

  // The devices as start-up left them (serials, zeroed offsets, stuck gauges), nullptr before
  // start-up; their start-up results are not written again after start_up() returned.
  const devices::X2Device* device(int exo) const { return devices_[exo].get(); }
  // ---- diagnostics ----
  const ClockStats& clock_stats() const { return clock_->stats(); }  // loop thread's view
  // The loop's timing since start-up: every tick's start lateness (real time only) and duration
  // in fixed-bin histograms, the clock's overruns and skipped periods, what the loop thread was
  // granted. Not while the loop thread runs (std::logic_error): after stop(), or stepped.
  log::LoopTiming loop_timing() const;
  const model::ExoModel& model(int exo) const { return *models_[exo]; }

 private:
  friend class EngineTester;  // tests/engine/engine_tester.hpp: the devices, the buses
  Engine(const DyadConfig& config, std::unique_ptr<BusBackend> backend, EngineOptions options);
  CommandResult push(const Command& c);
  StartupResult do_start_up();
  StartupResult check_bus_load();
  StartupResult zero_strain_gauges();
  void loop_main();
  void print(const std::string& line);
  double session_time(Time t) const;
  TickLog::Stamp stamp() const { return {s_.time, s_.tick, trial_.index()}; }

  // The tick (engine_tick.cpp): the stages in their order, one call each.
  void tick();
  void begin_tick();     // the clock: the tick's time and dt; the supervisor's new tick
  void between_ticks();  // the commands, the asynchronous requests, the trial's planned end
  void sync();
  void collect();
  void estimate();
  void couple();
  void control();
  void supervise();
  void write();
  void log();
  void publish();
  // Parts of the stages.
  void apply_commands();
  void carry_out(const CommandEffects& effects);
  void measure(int exo);
  void update_torque_states();
  void render(int exo);
  void react_to_faults();
  void stop_exo(int exo);
  void command_stopped(int exo);
  void end_trial_now(log::ParamSource source);
  void finish_trial();
  bool rendering(int exo) const;
  bool coupling_idle() const;
  CommandTargets command_targets();

  DyadConfig config_;
  EngineOptions options_;
  std::unique_ptr<EngineClock> clock_;
  // Resources: built once (WECC and the coupling again by tighten_limits, between trials).
  std::array<std::unique_ptr<const model::ExoModel>, kExos> models_;
  std::array<std::unique_ptr<model::ModelData>, kExos> model_data_;
  std::array<std::unique_ptr<control::StateEstimator>, kExos> estimators_;
  std::array<std::unique_ptr<control::Wecc>, kExos> wecc_;
  std::unique_ptr<coupling::Coupling> coupling_;
  Supervisor supervisor_;
  std::unique_ptr<BusBackend> backend_;
  std::array<std::unique_ptr<devices::X2Device>, kExos> devices_;
  std::unique_ptr<TickLog> log_;

  CommandQueue commands_;
  Seqlock<Snapshot> snapshot_;

  // The loop's state (loop thread only): this tick's, and the parts that span ticks.
  TickState s_;
  TorqueStates torque_;
  TrialBook trial_;
  SessionEnd session_end_;
  CommandHandler handler_;
  RmsWindow rms_;
  Time t0_{}, last_tick_{};
  std::array<std::uint64_t, kExos> held_ticks_{};
  std::array<std::array<std::uint64_t, 2>, kExos> heel_strikes_{};  // [left, right], session
  can::Clock::time_point tick_wall_{};
  double sync_us_ = 0;
  // The timing record: filled by the thread that runs the ticks, read once they have stopped.
  log::TimingHistogram lateness_, tick_time_;
  RealTimeGrant grant_;

  // Threads and flags.
  std::atomic<bool> started_up_{false};
  std::atomic<bool> running_{false};
  std::atomic<bool> stop_requested_{false};
  std::atomic<bool> cancelled_{false};
  std::atomic<bool> abort_requested_{false};
  std::atomic<bool> safe_stop_requested_{false};
  std::atomic<bool> transparency_requested_{false};
  std::atomic<double> published_time_{0};
  std::thread thread_;
  std::optional<std::promise<StartupResult>> startup_promise_;
  std::atomic<bool> startup_failed_{false};
};

}  // namespace exodyad::engine
