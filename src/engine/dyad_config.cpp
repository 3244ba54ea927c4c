#include "engine/dyad_config.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace exodyad::engine {

namespace {

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

// The shortest text that reads back as v, to 12 digits: 100.0000001 is not shown as 100 beside a
// bound of 100, and 16 deg through radians is not 16.000000000000004.
std::string exact(double v) {
  char b[40];
  for (int digits = 6; digits <= 12; ++digits) {
    std::snprintf(b, sizeof b, "%.*g", digits, v);
    if (std::strtod(b, nullptr) == v) break;
  }
  return b;
}

[[noreturn]] void fail(const std::string& where, const std::string& why) {
  refuse_config(where, why);
}

// Runs a lower layer's validate() and puts the exo's name in front of its message.
template <typename F>
void nested(const std::string& where, F&& check) {
  try {
    check();
  } catch (const std::invalid_argument& e) {
    fail(where, e.what());
  }
}

constexpr double kDeg = std::numbers::pi / 180.0;
// The X2's mechanical range (CORC X2Robot: the end stops homing runs to; docs/hardware.md,
// Limits) and its drives' configured velocity trip.
constexpr double kHipMin = -40 * kDeg, kHipMax = 120 * kDeg, kKneeMin = 0, kKneeMax = 120 * kDeg;
constexpr double kVelocityTrip = 4.5;  // rad/s
// Below this a check of a fault that lasts (a saturated gauge, a missing PDO) still fires while
// the fault is young: the controller runs on a bad value for at most this long.
constexpr double kLongestBlindSpan = 0.1;  // s

std::string with_unit(double v, const char* unit) { return exact(v) + unit; }
bool within_blind_span(double ticks, const DyadConfig& d) {
  return ticks <= kLongestBlindSpan * d.rate_hz + 1e-9;
}
// "\"green\"", as the description writes a button (appended: a GCC 12 -Wrestrict false
// positive on "\"" + std::string).
std::string button_word(int button) {
  static constexpr const char* kWords[] = {"red", "blue", "yellow", "green"};
  std::string s(1, '"');
  s += button >= 0 && button < 4 ? kWords[button] : "none";
  s.push_back('"');
  return s;
}
// Over both legs of both exos (the limits are the dyad's, the same on A and B).
double largest(const DyadConfig& d, model::Vec4 control::JointLimits::*member, int joint) {
  double v = -std::numeric_limits<double>::infinity();
  for (const ExoConfig& e : d.exo)
    v = std::max({v, (e.wecc.limits.*member)[joint], (e.wecc.limits.*member)[joint + 2]});
  return v;
}
double smallest(const DyadConfig& d, model::Vec4 control::JointLimits::*member, int joint) {
  double v = std::numeric_limits<double>::infinity();
  for (const ExoConfig& e : d.exo)
    v = std::min({v, (e.wecc.limits.*member)[joint], (e.wecc.limits.*member)[joint + 2]});
  return v;
}

using D = const DyadConfig&;
const SupervisorConfig& sup(D d) { return d.supervisor; }
const devices::X2Config& x2(D d, int exo) { return d.exo[exo].hw; }

// Every bound of real exos, in the order exodyad-safety(7) lists them.
const RealExoBound kRealExoBounds[] = {
    {"supervisor.torque_margin", false, "at most 1",
     "a drive's measured torque may pass twice limits.motor_torque before torque_limit trips",
     [](D d, int) { return sup(d).torque_margin <= 1; },
     [](D d, int) { return exact(sup(d).torque_margin); }},
    {"supervisor.velocity_margin", false, "at most 2",
     "a joint may pass three times limits.velocity before velocity_limit trips",
     [](D d, int) { return sup(d).velocity_margin <= 2; },
     [](D d, int) { return exact(sup(d).velocity_margin); }},
    {"supervisor.power_margin", false, "at most 2",
     "the measured power may pass three times limits.power before power_limit trips",
     [](D d, int) { return sup(d).power_margin <= 2; },
     [](D d, int) { return exact(sup(d).power_margin); }},
    {"supervisor.range_margin", false, "at most 15 deg",
     "a joint may leave limits.rom by more than 15 deg before range_limit trips",
     [](D d, int) { return sup(d).range_margin <= 15 * kDeg + 1e-12; },
     [](D d, int) { return with_unit(sup(d).range_margin / kDeg, " deg"); }},
    {"supervisor.tilt_max", false, "at most 45 deg",
     "a fall would be noticed only past 45 deg of backpack pitch (tilt)",
     [](D d, int) { return sup(d).tilt_max <= 45 * kDeg + 1e-12; },
     [](D d, int) { return with_unit(sup(d).tilt_max / kDeg, " deg"); }},
    {"supervisor.tilt_rate_max", false, "at most 180 deg/s",
     "a fall would be noticed only past a backpack pitch rate of 180 deg/s (tilt_rate)",
     [](D d, int) { return sup(d).tilt_rate_max <= 180 * kDeg + 1e-12; },
     [](D d, int) { return with_unit(sup(d).tilt_rate_max / kDeg, " deg/s"); }},
    {"supervisor.strain_saturation", false, "at most 300 Nm",
     "a gauge saturated at its amplifier's range (walking peaks near 110 Nm) would go unnoticed "
     "(strain_saturated)",
     [](D d, int) { return sup(d).strain_saturation <= 300; },
     [](D d, int) { return with_unit(sup(d).strain_saturation, " Nm"); }},
    {"supervisor.strain_saturation_samples", false, "at most 0.1 s of ticks, 33 at 333 Hz",
     "the controller would run on a saturated gauge for more than 0.1 s (strain_saturated)",
     [](D d, int) { return within_blind_span(sup(d).strain_saturation_samples, d); },
     [](D d, int) { return exact(sup(d).strain_saturation_samples); }},
    {"supervisor.strain_stuck_time", false, "at most 1 s",
     "the controller would run on a frozen gauge for more than 1 s (strain_stuck)",
     [](D d, int) { return sup(d).strain_stuck_time <= 1; },
     [](D d, int) { return with_unit(sup(d).strain_stuck_time, " s"); }},
    {"supervisor.strain_stuck_motion", false, "at most 10 deg",
     "a frozen gauge would count as stuck only after more than 10 deg of joint motion "
     "(strain_stuck)",
     [](D d, int) { return sup(d).strain_stuck_motion <= 10 * kDeg + 1e-12; },
     [](D d, int) { return with_unit(sup(d).strain_stuck_motion / kDeg, " deg"); }},
    {"supervisor.overrun_window", false, "at least 0.5 s",
     "a loop that keeps losing whole periods would not count as overrunning (overrun)",
     [](D d, int) { return sup(d).overrun_window >= 0.5; },
     [](D d, int) { return with_unit(sup(d).overrun_window, " s"); }},
    {"supervisor.abort_ramp_timeout", false, "at most 10 s",
     "an abort whose ramp does not end would keep the coupling on for more than 10 s",
     [](D d, int) { return sup(d).abort_ramp_timeout <= 10; },
     [](D d, int) { return with_unit(sup(d).abort_ramp_timeout, " s"); }},
    {"limits.velocity.hip", false, "at most 257.8 deg/s, 4.5 rad/s",
     "WECC would drive a hip past the X2 drives' configured velocity trip",
     [](D d, int) {
       return largest(d, &control::JointLimits::velocity_max, 0) <= kVelocityTrip + 1e-12;
     },
     [](D d, int) {
       return with_unit(largest(d, &control::JointLimits::velocity_max, 0) / kDeg, " deg/s");
     }},
    {"limits.velocity.knee", false, "at most 257.8 deg/s, 4.5 rad/s",
     "WECC would drive a knee past the X2 drives' configured velocity trip",
     [](D d, int) {
       return largest(d, &control::JointLimits::velocity_max, 1) <= kVelocityTrip + 1e-12;
     },
     [](D d, int) {
       return with_unit(largest(d, &control::JointLimits::velocity_max, 1) / kDeg, " deg/s");
     }},
    {"limits.rom.hip.min", false, "at least -40 deg",
     "the range check could not trip before the X2's hip end stop",
     [](D d, int) { return smallest(d, &control::JointLimits::q_min, 0) >= kHipMin - 1e-12; },
     [](D d, int) {
       return with_unit(smallest(d, &control::JointLimits::q_min, 0) / kDeg, " deg");
     }},
    {"limits.rom.hip.max", false, "at most 120 deg",
     "the range check could not trip before the X2's hip end stop",
     [](D d, int) { return largest(d, &control::JointLimits::q_max, 0) <= kHipMax + 1e-12; },
     [](D d, int) {
       return with_unit(largest(d, &control::JointLimits::q_max, 0) / kDeg, " deg");
     }},
    {"limits.rom.knee.min", false, "at least 0 deg",
     "the range check could not trip before the X2's knee end stop",
     [](D d, int) { return smallest(d, &control::JointLimits::q_min, 1) >= kKneeMin - 1e-12; },
     [](D d, int) {
       return with_unit(smallest(d, &control::JointLimits::q_min, 1) / kDeg, " deg");
     }},
    {"limits.rom.knee.max", false, "at most 120 deg",
     "the range check could not trip before the X2's knee end stop",
     [](D d, int) { return largest(d, &control::JointLimits::q_max, 1) <= kKneeMax + 1e-12; },
     [](D d, int) {
       return with_unit(largest(d, &control::JointLimits::q_max, 1) / kDeg, " deg");
     }},
    {"drive_torque_limit", true, "not 0",
     "0 keeps the drive's own torque limit, which limits.motor_torque cannot be checked against",
     [](D d, int i) { return x2(d, i).drive_torque_limit > 0; },
     [](D d, int i) { return with_unit(x2(d, i).drive_torque_limit, " Nm"); }},
    {"max_missing_cycles", true, "at most 0.1 s of ticks, 33 at 333 Hz",
     "the controller would run on a held estimate for more than 0.1 s before pdo_missing",
     [](D d, int i) { return within_blind_span(x2(d, i).max_missing_cycles, d); },
     [](D d, int i) { return exact(x2(d, i).max_missing_cycles); }},
    {"handle.present", true, "true",
     "without the handle node there is no dead-man switch and no e-stop",
     [](D d, int i) { return x2(d, i).handle.present; },
     [](D d, int i) { return std::string(x2(d, i).handle.present ? "true" : "false"); }},
    {"handle.dead_man_button", true, "a button",
     "\"none\" leaves the exo without a dead-man switch",
     [](D d, int i) { return !x2(d, i).handle.present || x2(d, i).handle.dead_man_button >= 0; },
     [](D d, int i) { return button_word(x2(d, i).handle.dead_man_button); }},
    {"handle.estop_button", true, "a button", "\"none\" leaves the exo without an e-stop button",
     [](D d, int i) { return !x2(d, i).handle.present || x2(d, i).handle.estop_button >= 0; },
     [](D d, int i) { return button_word(x2(d, i).handle.estop_button); }},
    {"imu.present", true, "true",
     "without the backpack IMU there is no fall detection (tilt, tilt_rate)",
     [](D d, int i) { return x2(d, i).imu.present; },
     [](D d, int i) { return std::string(x2(d, i).imu.present ? "true" : "false"); }},
    {"heartbeat.drive_consumer_ms", true, "1 to 500 ms, not 0 (off)",
     "the drives would keep their torque for longer than 500 ms after the program died, or "
     "forever with 0",
     [](D d, int i) {
       const unsigned ms = x2(d, i).heartbeat.drive_consumer_ms;
       return ms > 0 && ms <= 500;
     },
     [](D d, int i) { return with_unit(x2(d, i).heartbeat.drive_consumer_ms, " ms"); }},
    {"heartbeat.node_period_ms", true, "not 0",
     "0 turns the nodes' heartbeats off: a silent node is never heartbeat_lost",
     [](D d, int i) { return x2(d, i).heartbeat.node_period_ms > 0; },
     [](D d, int i) { return with_unit(x2(d, i).heartbeat.node_period_ms, " ms"); }},
    {"heartbeat.master_consumer_ms", true, "at most 500 ms",
     "a silent node would be heartbeat_lost only after more than 500 ms",
     [](D d, int i) { return x2(d, i).heartbeat.master_consumer_ms <= 500; },
     [](D d, int i) { return with_unit(x2(d, i).heartbeat.master_consumer_ms, " ms"); }},
};

constexpr const char* kIpoptRefusal =
    "\"ipopt\" cannot run the loop in real time: it allocates, takes a process-wide lock and "
    "needs 1.8 ms median, 9.4 ms at the 99th percentile per solve, two solves per 3 ms tick; it "
    "is the reference solver of the tests and of the stepped clock (the simulated dyad with "
    "--fast): use \"active_set\"";

std::string exo_key(int exo, const char* key) { return std::string(exo == 0 ? "A." : "B.") + key; }

// "A.heartbeat.drive_consumer_ms" as validate() names fields: "exo A: heartbeat.drive_...".
std::string field_of(const DyadConfig& d, const std::string& key) {
  for (int i = 0; i < kExos; ++i) {
    const std::string prefix = exo_key(i, "");
    if (key.rfind(prefix, 0) == 0)
      return "exo " + d.exo[i].hw.name + ": " + key.substr(prefix.size());
  }
  return key;
}

// Every override names a bound, once, with a reason that fits the log.
void check_overrides(const std::vector<SafetyOverride>& overrides) {
  for (std::size_t k = 0; k < overrides.size(); ++k) {
    const SafetyOverride& o = overrides[k];
    bool known = false;
    for (const RealExoBound& b : kRealExoBounds)
      for (int i = 0; i < (b.per_exo ? kExos : 1); ++i)
        known = known || o.key == (b.per_exo ? exo_key(i, b.key) : std::string(b.key));
    if (!known)
      fail("overrides." + o.key,
           "not a bound of real exos that can be overridden (exodyad-safety(7) lists them)");
    if (o.reason.find_first_not_of(" \t\r\n") == std::string::npos)
      fail("overrides." + o.key, "give the reason for the override (a non-blank string)");
    if (o.reason.size() > kMaxOverrideReason)
      fail("overrides." + o.key, "the reason is " + std::to_string(o.reason.size()) +
                                     " characters; at most " + std::to_string(kMaxOverrideReason) +
                                     " (it is logged)");
    for (std::size_t m = 0; m < k; ++m)
      if (overrides[m].key == o.key) fail("overrides." + o.key, "given twice");
  }
}

}  // namespace

std::span<const RealExoBound> real_exo_bounds() { return kRealExoBounds; }

std::vector<DyadConfig::Exceeded> DyadConfig::exceeded_real_exo_bounds() const {
  std::vector<Exceeded> out;
  for (const RealExoBound& b : kRealExoBounds)
    for (int i = 0; i < (b.per_exo ? kExos : 1); ++i)
      if (!b.kept(*this, i))
        out.push_back({b.per_exo ? exo_key(i, b.key) : std::string(b.key), b.shown(*this, i), &b});
  return out;
}

model::ModelParameters default_exo_model() {
  model::ModelParameters p;
  p.rotor_inertia = model::Vec4::Constant(1.9);  // CORC's G: reflected rotor inertia per joint
  return p;
}

const char* to_string(StopMode mode) {
  switch (mode) {
    case StopMode::kZeroTorque:
      return "zero torque";
    case StopMode::kDamping:
      return "damping";
  }
  return "?";
}

std::array<ExoConfig, kExos> DyadConfig::default_exos() {
  std::array<ExoConfig, kExos> e{};
  e[0].hw.name = std::string(1, 'A');  // (not = "A": a GCC 12 -Wrestrict false positive)
  e[1].hw.name = std::string(1, 'B');
  return e;
}

std::int64_t DyadConfig::period_ns() const { return std::llround(1e9 / rate_hz); }

void DyadConfig::validate() const {
  if (!(std::isfinite(rate_hz) && rate_hz > 10 && rate_hz <= 1000))
    fail("rate_hz", "must be in (10, 1000] Hz (got " + num(rate_hz) + ")");
  if (!(std::isfinite(bus_load_ceiling) && bus_load_ceiling > 0 && bus_load_ceiling <= 100))
    fail("bus_load_ceiling", "must be in (0, 100] % (got " + num(bus_load_ceiling) + ")");
  if (urdf.empty()) fail("urdf", "must name the X2's URDF file");
  if (exo[0].hw.name == exo[1].hw.name)
    fail("exo names", "both exos are named '" + exo[0].hw.name + "'");

  for (int i = 0; i < kExos; ++i) {
    const ExoConfig& e = exo[i];
    const std::string w = "exo " + e.hw.name;
    nested(w, [&] { e.hw.validate(); });
    nested(w + ": estimator", [&] { e.estimator.validate(); });
    nested(w + ": wecc", [&] {
      control::WeccConfig c = e.wecc;
      c.rotor_inertia = e.model.rotor_inertia;
      c.validate();
    });
    if (!(e.bitrate >= 10'000 && e.bitrate <= 1'000'000))
      fail(w + ": bitrate", "must be in [10000, 1000000] bit/s (got " + num(e.bitrate) + ")");
    if (!(e.model.rotor_inertia.allFinite() && (e.model.rotor_inertia.array() >= 0).all()))
      fail(w + ": model.rotor_inertia", "must be finite and >= 0 kg m^2");
  }

  nested("coupling_limits", [&] {
    if (auto why = coupling::validate(coupling_limits)) throw std::invalid_argument(*why);
  });

  const SupervisorConfig& s = supervisor;
  if (!(std::isfinite(s.stop_damping) && s.stop_damping >= 0))
    fail("supervisor.stop_damping", "must be >= 0 Nm s/rad (got " + num(s.stop_damping) + ")");
  if (!(std::isfinite(s.abort_ramp_timeout) && s.abort_ramp_timeout > 0))
    fail("supervisor.abort_ramp_timeout", "must be > 0 s (got " + num(s.abort_ramp_timeout) + ")");
  if (!(std::isfinite(s.enable_timeout) && s.enable_timeout > 0))
    fail("supervisor.enable_timeout", "must be > 0 s (got " + num(s.enable_timeout) + ")");
  if (!(s.drop_ramp_time > 0 && s.drop_ramp_time <= 1))
    fail("supervisor.drop_ramp_time", "must be in (0, 1] s (got " + num(s.drop_ramp_time) + ")");
  // Margins are finite and >= 0; limits and times > 0 (inf turns a check off).
  struct Bound {
    const char* field;
    double value;
    const char* unit;
    bool positive;
  };
  for (const Bound& b : {Bound{"torque_margin", s.torque_margin, "", false},
                         Bound{"velocity_margin", s.velocity_margin, "", false},
                         Bound{"power_margin", s.power_margin, "", false},
                         Bound{"range_margin", s.range_margin, " rad", false},
                         Bound{"strain_stuck_motion", s.strain_stuck_motion, " rad", false},
                         Bound{"tilt_max", s.tilt_max, " rad", true},
                         Bound{"tilt_rate_max", s.tilt_rate_max, " rad/s", true},
                         Bound{"strain_saturation", s.strain_saturation, " Nm", true},
                         Bound{"strain_stuck_time", s.strain_stuck_time, " s", true},
                         Bound{"overrun_window", s.overrun_window, " s", true}}) {
    const bool ok = b.positive ? b.value > 0 : std::isfinite(b.value) && b.value >= 0;
    if (!ok)
      fail(std::string("supervisor.") + b.field,
           std::string(b.positive ? "must be > 0" : "must be >= 0") + b.unit +
               (b.positive ? " (inf = off)" : "") + " (got " + num(b.value) + ")");
  }
  if (s.strain_saturation_samples < 1)
    fail("supervisor.strain_saturation_samples", "must be >= 1 (got 0)");
  if (s.max_overruns > 31)
    fail("supervisor.max_overruns",
         "must be in 0..31 (got " + std::to_string(s.max_overruns) + ")");

  if (realtime.priority < 0 || realtime.priority > 99)
    fail("realtime.priority",
         "must be in 0..99 (0: no SCHED_FIFO) (got " + std::to_string(realtime.priority) + ")");
  if (!(realtime.pdo_wait_fraction > 0 && realtime.pdo_wait_fraction < 1))
    fail("realtime.pdo_wait_fraction",
         "must be in (0, 1) of the period (got " + num(realtime.pdo_wait_fraction) + ")");

  for (int i = 0; i < kExos; ++i) {
    const devices::X2Config& x = exo[i].hw;
    if (x.drive_torque_limit <= 0) continue;  // not written: a real exo needs an override
    for (int j = 0; j < 2; ++j) {
      const double limit =
          std::max(exo[i].wecc.limits.torque_max[j], exo[i].wecc.limits.torque_max[j + 2]);
      if (limit > x.drive_torque_limit)
        fail(std::string("limits.motor_torque.") + (j == 0 ? "hip" : "knee"),
             exact(limit) + " Nm is above exo " + x.name + "'s drive_torque_limit " +
                 exact(x.drive_torque_limit) +
                 " Nm, the torque its drives are set to trip at (0x6072): WECC would command "
                 "torques the drive refuses; lower the limit or raise drive_torque_limit");
    }
  }

  check_overrides(safety_overrides);
}

void DyadConfig::validate_for_real_exos() const {
  validate_for_real_time();  // real exos never run on the stepped clock
  for (const Exceeded& x : exceeded_real_exo_bounds()) {
    if (overridden(x.key)) continue;
    fail(field_of(*this, x.key),
         x.value + " is beyond what real exos keep (" + x.bound->bound + "): " + x.bound->why +
             "; to run anyway, override it with a reason: overrides = { [\"" + x.key +
             "\"] = \"why\" } (exodyad-safety(7))");
  }
  for (const SafetyOverride& o : safety_overrides) {
    bool needed = false;
    for (const Exceeded& x : exceeded_real_exo_bounds()) needed = needed || x.key == o.key;
    if (!needed)
      fail("overrides." + o.key,
           "overrides nothing: " + o.key + " keeps its bound; remove the override");
  }
}

void DyadConfig::validate_for_real_time() const {
  for (int i = 0; i < kExos; ++i)
    if (exo[i].wecc.solver == control::SolverKind::kIpopt)
      fail("exo " + exo[i].hw.name + ": wecc.solver", kIpoptRefusal);
}

bool DyadConfig::overridden(const std::string& key) const {
  for (const SafetyOverride& o : safety_overrides)
    if (o.key == key) return true;
  return false;
}

void refuse_config(const std::string& where, const std::string& why) {
  throw std::invalid_argument("dyad: " + where + ": " + why);
}

}  // namespace exodyad::engine
