// What a dyad must satisfy before an engine drives it: DyadConfig::validate() (every dyad) and
// the backend's own checks (the simulated dyad's, or real exos'), as a hardware description
// runs them (script::validate_dyad): the defaults hw/sim-dyad.lua mirrors, and bad values named
// with field and reason.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <functional>
#include <limits>
#include <map>
#include <string>

#include "backends/simulated_backend.hpp"
#include "backends/simulator_settings.hpp"
#include "backends/socketcan_backend.hpp"
#include "engine/dyad_config.hpp"
#include "engine/engine.hpp"

namespace exodyad::engine {
namespace {

using ::testing::HasSubstr;

// A dyad as a hardware description gives it: the engine's configuration, which backend drives
// it, and the simulator's settings.
struct Described : DyadConfig {
  bool simulated = true;
  backends::SimulatorSettings simulator;
};

Described sim() {
  Described d;
  static_cast<DyadConfig&>(d) = backends::simulated_dyad_defaults(EXODYAD_SOURCE_DIR "/hw/x2.urdf");
  return d;
}

std::string error_of(const Described& c) {
  try {
    c.validate();
    if (c.simulated) {
      backends::validate_simulated(c, c.simulator);
    } else {
      backends::validate_real_exos(c);
    }
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(DyadChecks, SimulatedDefaults) {
  const Described c = sim();
  EXPECT_NO_THROW(c.validate());
  EXPECT_TRUE(c.simulated);
  EXPECT_EQ(c.rate_hz, 333.0);
  EXPECT_EQ(c.bus_load_ceiling, 80.0);
  EXPECT_EQ(c.exo[0].hw.name, "A");
  EXPECT_EQ(c.exo[1].hw.name, "B");
  for (const ExoConfig& e : c.exo) {
    EXPECT_EQ(e.hw.can_interface, "simulated");
    EXPECT_EQ(e.hw.imu_interface, "simulated");
    EXPECT_EQ(e.model.rotor_inertia, model::Vec4::Constant(1.9));  // CORC's x2 configuration
    EXPECT_EQ(e.wecc.solver, control::SolverKind::kActiveSet);
  }
  // 1 / 333 Hz in whole nanoseconds, and the period in s is exactly that.
  EXPECT_EQ(c.period_ns(), 3'003'003);
  EXPECT_EQ(c.period(), 3'003'003 * 1e-9);
}

TEST(DyadChecks, BadValuesNameTheFieldAndTheReason) {
  struct Case {
    std::function<void(Described&)> edit;
    const char* expected;
  };
  const Case cases[] = {
      {[](Described& c) { c.rate_hz = 0; }, "dyad: rate_hz: must be in (10, 1000] Hz (got 0)"},
      {[](Described& c) { c.rate_hz = 5000; }, "rate_hz"},
      {[](Described& c) { c.bus_load_ceiling = 120; }, "bus_load_ceiling: must be in (0, 100]"},
      {[](Described& c) { c.urdf.clear(); }, "urdf: must name the X2's URDF"},
      {[](Described& c) { c.exo[1].hw.name = std::string(1, 'A'); }, "both exos are named 'A'"},
      {[](Described& c) { c.exo[0].hw.can_interface = "can0"; },
       "exo A: can_interface: the dyad is simulated, so every interface must be \"simulated\""},
      {[](Described& c) { c.exo[1].bitrate = 5; }, "exo B: bitrate"},
      {[](Described& c) { c.exo[0].wecc.limits.torque_max[0] = -1; }, "exo A: wecc:"},
      {[](Described& c) { c.exo[1].estimator.velocity_cutoff_hz = -1; }, "exo B: estimator:"},
      {[](Described& c) { c.exo[0].hw.drives[2].sign = 3; }, "dyad: exo A: "},
      {[](Described& c) { c.coupling_limits.joint_k_max = -5; }, "coupling_limits:"},
      {[](Described& c) { c.supervisor.abort_ramp_timeout = 0; },
       "supervisor.abort_ramp_timeout: must be > 0 s"},
      {[](Described& c) { c.supervisor.stop_damping = -1; }, "supervisor.stop_damping"},
      {[](Described& c) { c.realtime.priority = 120; }, "realtime.priority: must be in 0..99"},
      {[](Described& c) { c.realtime.pdo_wait_fraction = 1.5; }, "realtime.pdo_wait_fraction"},
      {[](Described& c) { c.simulator.users[1].mass = -3; }, "simulator: users[1]"},
  };
  for (const Case& k : cases) {
    Described c = sim();
    k.edit(c);
    EXPECT_THAT(error_of(c), HasSubstr(k.expected));
  }
}

TEST(DyadChecks, RealInterfacesMustBeDistinctAndNotSimulated) {
  Described c = sim();
  c.simulated = false;
  EXPECT_THAT(error_of(c), HasSubstr("exo A: can_interface: \"simulated\" needs the whole dyad "
                                     "simulated"));
  c.exo[0].hw.can_interface = "can0";
  c.exo[0].hw.imu_interface = "can1";
  c.exo[1].hw.can_interface = "can2";
  c.exo[1].hw.imu_interface = "can1";
  EXPECT_THAT(error_of(c), HasSubstr("exo B: imu_interface: interface 'can1' is used twice"));
  c.exo[1].hw.imu_interface = "can3";
  EXPECT_EQ(error_of(c), "");
  // An IMU on the main channel needs no interface of its own.
  c.exo[1].hw.imu.separate_channel = false;
  c.exo[1].hw.imu_interface = "can0";
  EXPECT_EQ(error_of(c), "");
  // Real drives need the real clock.
  try {
    Engine::create(c, backends::make_socketcan_backend(c), {});
    ADD_FAILURE() << "a stepped clock on real interfaces was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("the stepped clock needs the simulated dyad"));
  }
}

// ---- real exos: the bounds that keep a safety check on, and their overrides ------------------

Described real() {
  Described c = sim();
  c.simulated = false;
  const char* interfaces[2][2] = {{"can0", "can1"}, {"can2", "can3"}};
  for (int i = 0; i < kExos; ++i) {
    c.exo[i].hw.can_interface = interfaces[i][0];
    c.exo[i].hw.imu_interface = interfaces[i][1];
  }
  return c;
}

// One edit per bound that takes it just beyond (exo A for the per-exo keys); a new bound without
// an edit here fails the test below.
const std::map<std::string, std::function<void(Described&)>>& beyond_edits() {
  constexpr double kDeg = 3.14159265358979323846 / 180;
  static const std::map<std::string, std::function<void(Described&)>> edits = {
      {"supervisor.torque_margin", [](Described& c) { c.supervisor.torque_margin = 1e12; }},
      {"supervisor.velocity_margin", [](Described& c) { c.supervisor.velocity_margin = 2.01; }},
      {"supervisor.power_margin", [](Described& c) { c.supervisor.power_margin = 1e12; }},
      {"supervisor.range_margin", [](Described& c) { c.supervisor.range_margin = 16 * kDeg; }},
      {"supervisor.tilt_max",
       [](Described& c) { c.supervisor.tilt_max = std::numeric_limits<double>::infinity(); }},
      {"supervisor.tilt_rate_max", [](Described& c) { c.supervisor.tilt_rate_max = 4; }},
      {"supervisor.strain_saturation", [](Described& c) { c.supervisor.strain_saturation = 301; }},
      {"supervisor.strain_saturation_samples",
       [](Described& c) { c.supervisor.strain_saturation_samples = 34; }},  // 0.102 s at 333 Hz
      {"supervisor.strain_stuck_time", [](Described& c) { c.supervisor.strain_stuck_time = 2; }},
      {"supervisor.strain_stuck_motion",
       [](Described& c) { c.supervisor.strain_stuck_motion = 11 * kDeg; }},
      {"supervisor.overrun_window", [](Described& c) { c.supervisor.overrun_window = 1e-6; }},
      {"supervisor.abort_ramp_timeout",
       [](Described& c) { c.supervisor.abort_ramp_timeout = 1e12; }},
      {"limits.velocity.hip", [](Described& c) { c.exo[1].wecc.limits.velocity_max[2] = 5; }},
      {"limits.velocity.knee", [](Described& c) { c.exo[0].wecc.limits.velocity_max[1] = 5; }},
      {"limits.rom.hip.min", [](Described& c) { c.exo[0].wecc.limits.q_min[0] = -41 * kDeg; }},
      {"limits.rom.hip.max", [](Described& c) { c.exo[0].wecc.limits.q_max[2] = 121 * kDeg; }},
      {"limits.rom.knee.min", [](Described& c) { c.exo[1].wecc.limits.q_min[1] = -1 * kDeg; }},
      {"limits.rom.knee.max", [](Described& c) { c.exo[0].wecc.limits.q_max[3] = 130 * kDeg; }},
      {"A.drive_torque_limit", [](Described& c) { c.exo[0].hw.drive_torque_limit = 0; }},
      {"A.max_missing_cycles", [](Described& c) { c.exo[0].hw.max_missing_cycles = 34; }},
      {"A.handle.present", [](Described& c) { c.exo[0].hw.handle.present = false; }},
      {"A.handle.dead_man_button", [](Described& c) { c.exo[0].hw.handle.dead_man_button = -1; }},
      {"A.handle.estop_button", [](Described& c) { c.exo[0].hw.handle.estop_button = -1; }},
      {"A.imu.present", [](Described& c) { c.exo[0].hw.imu.present = false; }},
      {"A.heartbeat.drive_consumer_ms",
       [](Described& c) { c.exo[0].hw.heartbeat.drive_consumer_ms = 0; }},
      {"A.heartbeat.node_period_ms",
       [](Described& c) { c.exo[0].hw.heartbeat.node_period_ms = 0; }},
      {"A.heartbeat.master_consumer_ms",
       [](Described& c) { c.exo[0].hw.heartbeat.master_consumer_ms = 501; }},
  };
  return edits;
}

TEST(DyadChecks, RealExosKeepEveryBoundUnlessItIsOverridden) {
  EXPECT_EQ(error_of(real()), "") << "the defaults keep every bound";
  EXPECT_TRUE(real().exceeded_real_exo_bounds().empty());
  for (const RealExoBound& b : real_exo_bounds()) {
    const std::string key = (b.per_exo ? "A." : "") + std::string(b.key);
    const auto edit = beyond_edits().find(key);
    ASSERT_NE(edit, beyond_edits().end()) << "no test edit for the bound " << key;
    Described c = real();
    edit->second(c);
    // Refused, naming the key (per exo: "exo A: handle.present"), the bound and what it turns off.
    const std::string field =
        b.per_exo ? "dyad: exo A: " + std::string(b.key) + ": " : "dyad: " + key + ": ";
    const std::string why = error_of(c);
    EXPECT_EQ(why.rfind(field, 0), 0u) << key << ": " << why;
    EXPECT_THAT(why,
                HasSubstr(std::string("beyond what real exos keep (") + b.bound + "): " + b.why))
        << key;
    EXPECT_THAT(why, HasSubstr("overrides = { [\"" + key + "\"] = \"why\" }")) << key;
    // Exactly this key is beyond (the edit is not caught by another bound).
    const auto exceeded = c.exceeded_real_exo_bounds();
    ASSERT_EQ(exceeded.size(), 1u) << key;
    EXPECT_EQ(exceeded[0].key, key);
    // The simulated dyad keeps none of them; an override lets real exos run.
    Described simulated = sim();
    edit->second(simulated);
    EXPECT_EQ(error_of(simulated), "") << key;
    c.safety_overrides.push_back({key, "a test of the override"});
    EXPECT_EQ(error_of(c), "") << key;
  }
}

TEST(DyadChecks, PerExoBoundsHoldForBAsForA) {
  Described c = real();
  c.exo[1].hw.heartbeat.drive_consumer_ms = 0;
  EXPECT_THAT(error_of(c), HasSubstr("dyad: exo B: heartbeat.drive_consumer_ms: 0 ms is beyond"));
  c.safety_overrides.push_back({"A.heartbeat.drive_consumer_ms", "the wrong exo"});
  EXPECT_THAT(error_of(c), HasSubstr("exo B: heartbeat.drive_consumer_ms"));
  c.safety_overrides = {{"B.heartbeat.drive_consumer_ms", "B's drives lack 0x1016"}};
  EXPECT_EQ(error_of(c), "");
}

TEST(DyadChecks, OverridesNameABoundOnceWithAReasonAndAreNeeded) {
  Described c = real();
  c.exo[0].hw.handle.present = false;
  c.safety_overrides = {{"A.handle.presence", "no handle"}};
  EXPECT_THAT(error_of(c),
              HasSubstr("dyad: overrides.A.handle.presence: not a bound of real exos"));
  c.safety_overrides = {{"A.handle.present", "  "}};
  EXPECT_THAT(error_of(c), HasSubstr("overrides.A.handle.present: give the reason"));
  c.safety_overrides = {{"A.handle.present", std::string(121, 'x')}};
  EXPECT_THAT(error_of(c), HasSubstr("the reason is 121 characters; at most 120"));
  c.safety_overrides = {{"A.handle.present", "bench"}, {"A.handle.present", "twice"}};
  EXPECT_THAT(error_of(c), HasSubstr("overrides.A.handle.present: given twice"));
  // A stale override (the value keeps its bound) is refused on real exos.
  c.safety_overrides = {{"A.handle.present", "bench exo"}, {"supervisor.tilt_max", "old"}};
  EXPECT_THAT(error_of(c), HasSubstr("dyad: overrides.supervisor.tilt_max: overrides nothing"));
  c.safety_overrides.pop_back();
  EXPECT_EQ(error_of(c), "");
  // The simulated dyad checks the keys and reasons, but needs none of them.
  Described s = sim();
  s.safety_overrides = {{"supervisor.tilt_max", "kept for the lab"}};
  EXPECT_EQ(error_of(s), "");
  s.safety_overrides = {{"supervisor.tilt", "typo"}};
  EXPECT_THAT(error_of(s), HasSubstr("not a bound of real exos"));
}

TEST(DyadChecks, MotorTorqueLimitsStayWithinTheDrivesTorqueTrip) {
  for (Described c : {sim(), real()}) {
    c.exo[1].wecc.limits.torque_max[3] = 100.0000001;  // right knee of B; the trip is 100 Nm
    EXPECT_THAT(error_of(c),
                HasSubstr("dyad: limits.motor_torque.knee: 100.0000001 Nm is above exo B's "
                          "drive_torque_limit 100 Nm, the torque its drives are set to trip at"));
    c.exo[1].hw.drive_torque_limit = 120;
    EXPECT_EQ(error_of(c), "");
  }
  // Not written (0): nothing to compare with; real exos need the override for that.
  Described s = sim();
  s.exo[0].hw.drive_torque_limit = 0;
  s.exo[0].wecc.limits.torque_max[0] = 200;
  EXPECT_EQ(error_of(s), "");
}

TEST(DyadChecks, IpoptIsForTheSimulatedDyadOnTheSteppedClockOnly) {
  Described c = real();
  c.exo[1].wecc.solver = control::SolverKind::kIpopt;
  const std::string why = error_of(c);
  EXPECT_THAT(why, HasSubstr("dyad: exo B: wecc.solver: \"ipopt\" cannot run the loop in real "
                             "time: it allocates, takes a process-wide lock"));
  EXPECT_THAT(why, HasSubstr("use \"active_set\""));
  // Not even an override lets it run: there is no such bound.
  c.safety_overrides = {{"B.wecc.solver", "faster machine"}};
  EXPECT_THAT(error_of(c), HasSubstr("overrides.B.wecc.solver: not a bound"));
  // The simulated dyad: valid, but not for the real-time loop.
  Described s = sim();
  s.exo[0].wecc.solver = control::SolverKind::kIpopt;
  EXPECT_EQ(error_of(s), "");
  try {
    s.validate_for_real_time();
    ADD_FAILURE() << "ipopt accepted for the real-time loop";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("dyad: exo A: wecc.solver: \"ipopt\" cannot run"));
  }
  EXPECT_NO_THROW(sim().validate_for_real_time());
}
}  // namespace
}  // namespace exodyad::engine
