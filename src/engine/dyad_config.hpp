#pragma once
// Everything a hardware description says about the dyad, in SI, as the engine consumes it. Plain
// data: the script layer's loader fills it from hw/*.lua (hw/sim-dyad.lua by default), tests fill
// it in C++. Every field documents its unit and default; validate() names the field and the
// reason for any value it refuses.
//
// Two exos, A (index 0) and B (index 1). Per exo: the X2's CAN description (devices::X2Config,
// which also names its CAN interfaces), the controller's model of the exo, the estimator, WECC
// (limits, friction, solver). Per dyad: the control rate, the bus-load ceiling, the URDF, the
// coupling's limits, the supervisor, the real-time settings, the safety overrides. Nothing here
// says whether the buses lead to real X2s or to the simulated dyad: that is the bus backend's
// business (src/backends checks the interface names and, for the simulator, its own settings).
#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "control/state_estimator.hpp"
#include "control/wecc.hpp"
#include "coupling/settings.hpp"
#include "devices/x2_config.hpp"
#include "model/model.hpp"

namespace exodyad::engine {

inline constexpr int kExos = 2;  // A = 0, B = 1

// The controller's model of an X2: the URDF plus per-device overrides. Default: the URDF as is,
// with the reflected rotor inertia of the X2's drives (1.9 kg m^2 per joint, CORC's x2
// configuration; docs/hardware.md, Model parameters).
model::ModelParameters default_exo_model();

struct ExoConfig {
  // CAN nodes, drive mapping (counts, signs, offsets), strain-gauge and foot calibration, handle,
  // IMU, heartbeats, start-up timeouts, PDO supervision (max_missing_cycles: a PDO missing for
  // more than this many consecutive ticks is a fault, default 3). hw.name names the exo in every
  // message ("A", "B"). hw.can_interface / hw.imu_interface: the channels' names as the bus
  // backend reads them (SocketCAN interfaces, or "simulated" for the built-in simulator). The
  // IMU interface is used only when hw.imu.present and hw.imu.separate_channel.
  devices::X2Config hw;
  std::uint32_t bitrate = 1'000'000;  // bit/s of this exo's channels (bus load), default 1 Mbit/s
  // The controller's model (overrides of the URDF; rotor_inertia is also WECC's, see below).
  model::ModelParameters model = default_exo_model();
  // Signal conditioning, gait state (foot thresholds), IMU mounting (control/state_estimator.hpp).
  control::EstimatorConfig estimator;
  // WECC: virtual mass, weights, joint limits (torque, rate, power, velocity, range of motion),
  // friction compensation, solver (kActiveSet by default; kIpopt is the reference solver).
  // wecc.rotor_inertia is ignored: the engine uses model.rotor_inertia, so the estimator's and
  // WECC's model cannot disagree.
  control::WeccConfig wecc;
};

// How a stopped exo is held (reaction levels 2 and 3).
enum class StopMode : std::uint8_t {
  kZeroTorque,  // zero motor torque and the drives back to Switched On (torque off)
  kDamping,     // drives stay enabled, motor torque = -stop_damping * qd (within WECC's limits)
};
const char* to_string(StopMode mode);

struct SupervisorConfig {
  StopMode stop_mode = StopMode::kZeroTorque;  // default zero torque
  double stop_damping = 5.0;                   // Nm s/rad per joint, kDamping only; default 5
  // Abort: the coupling ramps down at the coupling layer's rates, then both exos stop; if the
  // ramp has not finished after this long they stop anyway. s, default 3.
  double abort_ramp_timeout = 3.0;
  // After enable_torque(), every drive must report Operation Enabled within this, else a fault.
  // s, default 1.
  double enable_timeout = 1.0;
  // PDO supervision: the bound is per exo, ExoConfig::hw.max_missing_cycles.

  // Reaction level 1 (drop the coupling, keep transparency): the desired interaction torques
  // fade from their last value before the fault to zero within this bound, no longer computed
  // from the partner. s, (0, 1], default 0.1 (33 ticks at 333 Hz).
  double drop_ramp_time = 0.1;

  // Joint limits: WECC's (the hardware description's, tightened by the protocol) are the
  // reference. WECC's commands must lie within them (checked with no margin); the measured state
  // trips only beyond them by these margins: WECC bounds what it commands with a one-tick
  // prediction from filtered velocities, and does not stop the users moving faster by their own
  // effort. The simulated paper conditions peak at 4.7 rad/s (knee of the follower, K = 100
  // Nm/rad) against a 3 rad/s limit, and at 140 W against 95 W. The measured-state checks catch
  // a runaway, not WECC's one-tick overshoot. Checked while the exo's torque is on.
  double torque_margin = 0.1;    // measured motor torque trips beyond (1 + this) torque_max
  double velocity_margin = 1.0;  // measured joint velocity trips beyond (1 + this) velocity_max
  double power_margin = 1.0;     // measured |torque x velocity| trips beyond (1 + this) power_max
  double range_margin = 0.1;     // rad; measured angle trips beyond [q_min, q_max] by this

  // Backpack tilt from the gravity vertical (a fall in progress), while the exo's torque is on.
  // Walking keeps the trunk within about +-10 deg (Winter 2009; the simulated users +-4 deg at
  // up to 0.7 rad/s).
  double tilt_max = 0.5;       // rad, |pitch|, default 0.5 (29 deg)
  double tilt_rate_max = 1.5;  // rad/s, |pitch rate|, default 1.5

  // Strain gauges. Saturated: |calibrated torque| at or beyond strain_saturation on
  // strain_saturation_samples consecutive samples (the gauge amplifier's range is not public:
  // uncertain; the simulator saturates at 150 Nm, walking peaks at about 110 Nm). Stuck: the
  // same raw value for strain_stuck_time while the joint moved by strain_stuck_motion (a live
  // gauge's noise changes the raw value within a few samples).
  double strain_saturation = 140.0;             // Nm
  std::uint32_t strain_saturation_samples = 3;  // consecutive samples, >= 1
  double strain_stuck_time = 0.1;               // s
  double strain_stuck_motion = 0.05;            // rad (about 3 deg)

  // Loop overruns (ticks after a stall of a whole period or more, RealClock): more than
  // max_overruns within overrun_window is a fault (the coupling's delay is no longer the
  // control period). max_overruns in 0..31.
  std::uint32_t max_overruns = 3;
  double overrun_window = 1.0;  // s
};

struct RealTimeConfig {
  // SCHED_FIFO priority of the loop thread (1..99), default 80; 0 = do not ask (SCHED_OTHER).
  int priority = 80;
  bool lock_memory = true;  // mlockall(MCL_CURRENT | MCL_FUTURE) at start(), default true
  // How long a tick waits for the cycle's PDOs after its SYNC, as a fraction of the period
  // (0, 1); default 0.75 (2.25 ms at 333 Hz: the 15 TPDOs of an X2 take ~1.8 ms of bus time at
  // 1 Mbit/s with worst-case stuffing).
  double pdo_wait_fraction = 0.75;
};

// A bound that a dyad of real exos keeps unless its description overrides it by name
// (exodyad-safety(7), SAFETY OVERRIDES): below it, a check of the supervisor, a heartbeat, the
// handle or the drive's own torque trip still does its work; beyond it, it is as good as off.
// The simulated dyad keeps none of these (tests widen them); every dyad keeps the bounds
// validate() enforces anyway.
struct DyadConfig;
struct RealExoBound {
  const char* key;    // as the description writes it; a per-exo key without its "A." / "B."
  bool per_exo;       // the key exists under A and under B
  const char* bound;  // in the description's units: "at most 1", "not 0"
  const char* why;    // what a value beyond it turns off
  bool (*kept)(const DyadConfig& dyad, int exo);
  std::string (*shown)(const DyadConfig& dyad, int exo);  // the value, description's units
};
std::span<const RealExoBound> real_exo_bounds();

// An explicit exception to a RealExoBound: the key ("A.heartbeat.drive_consumer_ms",
// "supervisor.torque_margin") and the operator's reason, which every run prints and logs.
struct SafetyOverride {
  std::string key;
  std::string reason;  // 1..kMaxOverrideReason characters, not blank
};
inline constexpr std::size_t kMaxOverrideReason = 120;  // fits an events.csv text with its key

struct DyadConfig {
  double rate_hz = 333.0;  // control rate, Hz, (10, 1000]; default 333 (the paper's 3 ms)
  // A layout whose load on any channel exceeds this is refused at start-up. %, (0, 100],
  // default 80.
  double bus_load_ceiling = 80.0;
  std::filesystem::path urdf = "hw/x2.urdf";  // the X2's URDF, both exos (and the plants)
  std::array<ExoConfig, kExos> exo = default_exos();
  // Ranges of the coupling's gains and the saturation of each desired interaction torque
  // (coupling/settings.hpp; the paper's UI ranges by default).
  coupling::CouplingLimits coupling_limits;
  SupervisorConfig supervisor;
  RealTimeConfig realtime;
  // The real-exo bounds this dyad is allowed to exceed, each with its reason. Every key must
  // name a bound of real_exo_bounds() (per exo: "A." or "B." before it); on real exos every
  // override must be needed (a stale one is refused). The simulated dyad ignores them.
  std::vector<SafetyOverride> safety_overrides;

  static std::array<ExoConfig, kExos> default_exos();  // names "A" and "B"

  // Throws std::invalid_argument "dyad: exo A: wecc: ..." naming the field and why: what every
  // dyad must satisfy, whatever drives it. The interface names are the backend's to check.
  void validate() const;
  // What real exos keep beyond validate() (the SocketCAN backend checks it): every RealExoBound
  // that is exceeded and not overridden, every override needed, and validate_for_real_time()
  // (real exos never run on the stepped clock). Throws as validate().
  void validate_for_real_exos() const;
  // What the real-time loop needs beyond validate() (the simulated dyad in real time, `exodyad
  // repl`, `exodyad run` without --fast): no exo on the Ipopt solver. Throws as validate().
  void validate_for_real_time() const;
  // The keys of the real-exo bounds this dyad exceeds ("A.heartbeat.drive_consumer_ms"), with
  // the value it has, in real_exo_bounds()' order, overridden or not.
  struct Exceeded {
    std::string key;    // "A.heartbeat.drive_consumer_ms"
    std::string value;  // "0 ms", "1e+12"
    const RealExoBound* bound;
  };
  std::vector<Exceeded> exceeded_real_exo_bounds() const;
  bool overridden(const std::string& key) const;  // named in safety_overrides
  // One control period in ns (rounded) and in s (exactly the ns value).
  std::int64_t period_ns() const;
  double period() const { return static_cast<double>(period_ns()) * 1e-9; }
};

// Throws std::invalid_argument("dyad: " + where + ": " + why), the form of every message of
// validate() (for the backends' own checks of a configuration).
[[noreturn]] void refuse_config(const std::string& where, const std::string& why);

}  // namespace exodyad::engine
