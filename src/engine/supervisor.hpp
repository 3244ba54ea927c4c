#pragma once
// The safety supervisor (docs/architecture.md, The tick): its checks run where their inputs
// first exist (collect, estimate, couple, control) and its reaction in the "supervise" stage of
// every tick. It collects faults, latches them, and decides the reaction level, from ONE table
// (kFaultTable in supervisor.cpp, the same table as in exodyad-safety(7); a test compares the
// two) that says for each kind of fault what happens:
//   level 1 kDropCoupling  the coupling is dropped on both exos: from the tick of the fault the
//                          desired interaction torques no longer come from the partner; they
//                          fade from their last value to zero within
//                          SupervisorConfig::drop_ramp_time (drop_torque()); both keep
//                          transparency;
//   level 2 kStopExo       the faulty exo is stopped (SupervisorConfig::stop_mode: zero torque
//                          with the drives back to Switched On, or damping) and the partner is
//                          decoupled in the same tick (desired interaction torque 0 at once; it
//                          keeps transparency);
//   level 3 kStopBoth      both exos are stopped.
// A fault on either exo always drops the coupling on both in the same tick: an unsafe motion
// must never be transmitted to the partner.
//
// Where it runs in the tick: the checks of a tick's inputs (readings, device events, the handle,
// strain gauges, measured joint state, estimates and tilt) run as soon as those exist, before
// the coupling, so a fault found in this tick's data decouples both exos before this tick's
// coupling torques are rendered; the checks of the outputs (coupling, WECC, the commands
// against the limits) run after them; the engine then applies level() to the commands it
// writes (engine_tick.cpp).
//
// Limits: the joint limits are WECC's (the hardware description's, tightened by the protocol:
// Engine::tighten_limits), the interaction-torque limits the coupling's; the engine passes the
// current ones to every check. Commands are held to the limits exactly; the measured state to
// the limits plus SupervisorConfig's margins (dyad_config.hpp says why).
//
// Faults latch: recovery is explicit (clear(), the operator's command), never automatic, and
// refused while a condition that raised a fault still holds (condition_holds()).
//
// A new kind is a FaultKind, a row in kFaultTable, a row in man/exodyad-safety.7 and a check
// that calls raise().
#include <array>
#include <cstdint>
#include <span>

#include "control/exo_state.hpp"
#include "control/wecc.hpp"
#include "coupling/coupling.hpp"
#include "coupling/settings.hpp"
#include "devices/x2_reading.hpp"
#include "engine/clock.hpp"
#include "engine/dyad_config.hpp"

namespace exodyad::engine {

enum class Reaction : std::uint8_t {
  kNone = 0,
  kDropCoupling = 1,
  kStopExo = 2,
  kStopBoth = 3,
};
const char* to_string(Reaction r);  // "none", "drop coupling", "stop exo", "stop both"

enum class FaultKind : std::uint8_t {
  kPdoMissing,     // a PDO missing for more than X2Config::max_missing_cycles ticks
  kNonFinite,      // NaN or Inf in a reading, an estimate, the coupling's or WECC's output
  kHeartbeatLost,  // a node's heartbeat missing beyond its consumer time
  kNodeReset,      // a node booted again after start-up
  kEmergency,      // an EMCY from a node
  kDriveFault,     // a drive in Fault / fault reaction, or left Operation Enabled by itself
  kEnableTimeout,  // drives not in Operation Enabled within SupervisorConfig::enable_timeout
  kBusOff,         // a channel went bus-off
  kLogFailure,     // the session writer failed or had to drop rows: stop rather than run unlogged
  kOperatorStop,   // request_safe_stop() (e.g. a second Ctrl-C)
  kTorqueLimit,    // a command beyond torque_max, or the measured torque beyond it + margin
  kTorqueRate,     // a command that moved further from the last one than torque_rate_max allows
  kVelocityLimit,  // a measured joint velocity beyond velocity_max + margin
  kPowerLimit,     // a command's or the measured |torque x velocity| beyond power_max (+ margin)
  kRangeLimit,     // a measured joint angle outside [q_min, q_max] by more than the margin
  kInteractionLimit,  // a desired interaction torque beyond the coupling's torque limit
  kTilt,              // the backpack's pitch beyond tilt_max (a fall in progress)
  kTiltRate,          // the backpack's pitch rate beyond tilt_rate_max (a fall in progress)
  kDeadMan,           // the dead-man switch (green button) released with torque on
  kEmergencyStop,     // the e-stop (red button) pressed
  kStrainSaturated,   // a strain gauge at its range for strain_saturation_samples samples
  kStrainStuck,       // a strain gauge's raw value frozen while its joint moves
  kOverrun,           // more than max_overruns loop overruns within overrun_window
  kCount,
};
inline constexpr int kFaultKinds = static_cast<int>(FaultKind::kCount);

static_assert(kFaultKinds <= 32, "latched faults are bits of a std::uint32_t");

struct FaultRule {
  FaultKind kind;
  const char* name;  // events.csv text token: "pdo_missing"
  Reaction on_exo;   // when raised for one exo (kStopExo: that exo; the partner is decoupled)
  Reaction on_dyad;  // when raised for the dyad as a whole (kStopExo is not used here)
  const char* why;   // the man page's sentence
};
// One row per FaultKind, in enum order.
extern const std::array<FaultRule, kFaultKinds> kFaultTable;
const FaultRule& rule(FaultKind kind);

inline constexpr int kBothExos = -1;  // a fault of the dyad, not of one exo

// One fault as raised in a tick (the engine turns it into a Fault event).
struct FaultRecord {
  FaultKind kind = FaultKind::kNonFinite;
  std::int8_t exo = kBothExos;
  char detail[128] = {};  // "strain gauge, left knee missing for more than 3 cycles"
};

class Supervisor {
 public:
  static constexpr int kMaxRecordsPerTick = 16;

  explicit Supervisor(const SupervisorConfig& config);
  const SupervisorConfig& config() const { return config_; }

  // time: the tick's session time, s (the time base of stuck gauges, overrun windows, fades).
  void begin_tick(double time = 0);

  // ---- checks (each may raise) ----
  // `armed`: the exo's torque is on (enabling or enabled, not stopped). Checks that only matter
  // while the exo can push its user raise only then; their conditions are tracked always.
  // Missing-PDO bound (reading.missing_fault) and non-finite values in a reading.
  void check_reading(int exo, const devices::X2Reading& reading);
  // A devices event: heartbeat, EMCY, drive faults, bus-off, missing-PDO faults.
  void check_device_event(int exo, const devices::X2Event& event);
  void check_estimate(int exo, const control::ExoState& state);
  void check_coupling(const coupling::CouplingOutput& out);
  void check_wecc(int exo, const control::WeccOutput& out);
  // The handle: e-stop pressed (always), dead-man released (when armed).
  void check_handle(int exo, const devices::X2Reading& reading, bool armed);
  // Strain gauges saturated or stuck (fresh samples only; always).
  void check_strain_gauges(int exo, const devices::X2Reading& reading);
  // The measured joint state (drive torque actual, velocity, their product, angle) against the
  // limits plus the margins (fresh drive samples only; when armed). last_command: what the
  // drives were told in the previous tick (their torque actual follows it, also across a
  // tightening of the limits between two ticks).
  void check_joint_state(int exo, const devices::X2Reading& reading,
                         const control::JointLimits& limits, const model::Vec4& last_command,
                         bool armed);
  // Backpack pitch and pitch rate of the estimate (when armed; the condition always).
  void check_tilt(int exo, const control::ExoState& state, bool armed);
  // The desired interaction torques against the coupling's limits (a dyad fault, level 1).
  void check_interaction(const coupling::CouplingOutput& out, const coupling::CouplingLimits& lim);
  // The motor torque command about to be written, against the limits with no margin: torque,
  // power with the velocity WECC bounded it with (the estimate's qd), and the rate against the
  // command written in the tick before (`previous`, dt s ago): one step of torque_rate_max dt,
  // or further only as far as it takes to come back within this tick's torque and power box
  // (WECC's rule when the box shrinks faster than the rate allows).
  void check_command(int exo, const model::Vec4& command, const model::Vec4& previous,
                     const model::Vec4& qd, const control::JointLimits& limits, double dt);
  // Overruns of the loop's clock within the window (real time; a stepped clock has none).
  void check_overruns(const ClockStats& stats);

  // Raise a fault (latched). exo = kBothExos for the dyad. detail: printf-style, no allocation.
  void raise(FaultKind kind, int exo, const char* format, ...)
      __attribute__((format(printf, 4, 5)));

  // ---- the verdict ----
  Reaction level() const { return level_; }
  bool coupling_dropped() const { return level_ != Reaction::kNone; }
  bool exo_stopped(int exo) const { return stopped_[exo]; }
  // Faults raised this tick (at most kMaxRecordsPerTick; more are counted in overflowed()).
  std::span<const FaultRecord> new_faults() const { return {records_.data(), n_records_}; }
  // True if this tick raised the reaction level or stopped another exo.
  bool escalated() const { return escalated_; }
  std::uint32_t latched(int exo) const { return latched_[exo + 1]; }  // bits of FaultKind
  std::uint32_t latched_any() const { return latched_[0] | latched_[1] | latched_[2]; }
  std::uint64_t total_faults() const { return total_; }
  std::uint64_t overflowed() const { return overflowed_; }

  // Level 1: the desired interaction torque of `exo` this tick (0 unless a level-1 drop is
  // fading: then its last value before the fault, scaled down linearly to 0 within
  // drop_ramp_time; dt = the tick's period). Level 2 and 3 end a fade at once.
  model::Vec5 drop_torque(int exo, double dt) const;
  bool drop_fading() const { return fading_; }
  // The desired interaction torques this tick rendered (the engine, after supervising): where a
  // level-1 fade starts from.
  void note_rendered(const model::Vec5& a, const model::Vec5& b);

  // A condition behind a latched fault that still holds now (dead-man released, e-stop
  // pressed, tilt, a saturated or stuck gauge): writes "exo A: dead_man: ..." into why.
  bool condition_holds(char* why, std::size_t n, const char* const names[kExos]) const;
  std::uint32_t conditions(int exo) const { return condition_[exo]; }  // bits of FaultKind

  // Explicit recovery: forgets every latched fault (and any fade). The caller checks the
  // conditions first.
  void clear();

 private:
  struct GaugeTrack {
    bool valid = false;
    std::int32_t raw = 0;
    double since = 0;             // s, the time the raw value was first seen
    double q_min = 0, q_max = 0;  // rad, the joint's range since
    std::uint32_t saturated = 0;  // consecutive samples at the range
  };
  void set_condition(int exo, FaultKind kind, bool on);
  SupervisorConfig config_;
  Reaction level_ = Reaction::kNone;
  std::array<bool, kExos> stopped_{};
  std::array<std::uint32_t, kExos + 1> latched_{};  // [0] dyad, [1] A, [2] B
  std::array<FaultRecord, kMaxRecordsPerTick> records_{};
  std::size_t n_records_ = 0;
  bool escalated_ = false;
  std::uint64_t total_ = 0, overflowed_ = 0;
  double time_ = 0;

  std::array<std::uint32_t, kExos> condition_{};
  std::array<std::array<GaugeTrack, devices::kJoints>, kExos> gauges_{};
  // Level-1 fade.
  std::array<model::Vec5, kExos> rendered_{model::Vec5::Zero(), model::Vec5::Zero()};
  std::array<model::Vec5, kExos> fade_from_{model::Vec5::Zero(), model::Vec5::Zero()};
  double fade_start_ = 0;
  bool fading_ = false;
  // Overruns: the times of the most recent ones (a ring of max_overruns + 1).
  std::array<double, 32> overrun_times_{};
  std::uint32_t overrun_next_ = 0, overruns_seen_ = 0;
  std::uint64_t last_overruns_ = 0;
  bool overrun_baseline_ = false;
};

}  // namespace exodyad::engine
