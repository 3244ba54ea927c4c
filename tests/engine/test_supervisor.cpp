// The supervisor's table and levels: a fault on either exo drops the coupling on both; an
// exo-specific fault stops that exo (level 2), faults on both or of the dyad stop both (level 3);
// faults latch until clear(). Then each check of the safety supervisor (exodyad-safety(7)) on
// hand-made inputs: the handle, strain gauges (saturated, stuck), the measured joint state against
// the limits plus margins, the commands against the limits, tilt, the coupling's interaction-torque
// limits, loop overruns; the level-1 fade; the conditions that refuse a recovery; the new
// configuration fields.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>

#include "backends/simulator_settings.hpp"
#include "engine/dyad_config.hpp"
#include "engine/supervisor.hpp"

namespace exodyad::engine {
namespace {

using ::testing::HasSubstr;

TEST(FaultTable, OneRowPerKindInOrderWithDocumentation) {
  for (int k = 0; k < kFaultKinds; ++k) {
    EXPECT_EQ(static_cast<int>(kFaultTable[k].kind), k);
    EXPECT_NE(std::string(kFaultTable[k].name), "");
    EXPECT_NE(std::string(kFaultTable[k].why), "");
    // Every fault at least drops the coupling (a fault on either exo drops it on both:
    // docs/architecture.md).
    EXPECT_GE(kFaultTable[k].on_exo, Reaction::kDropCoupling);
    EXPECT_GE(kFaultTable[k].on_dyad, Reaction::kDropCoupling);
  }
  EXPECT_EQ(rule(FaultKind::kPdoMissing).on_exo, Reaction::kStopExo);
  EXPECT_EQ(rule(FaultKind::kNonFinite).on_exo, Reaction::kStopExo);
  EXPECT_EQ(rule(FaultKind::kLogFailure).on_dyad, Reaction::kStopBoth);
}

TEST(Supervisor, ExoFaultStopsThatExoAndDecouplesThePartner) {
  Supervisor s{SupervisorConfig{}};
  s.begin_tick();
  EXPECT_FALSE(s.coupling_dropped());
  devices::X2Reading r;
  r.missing_fault = true;
  r.expected_mask = 0xFFFF;
  r.consecutive_missing[devices::kSlotStrain + 1] = 4;
  r.max_consecutive_missing = 4;
  s.check_reading(1, r);
  EXPECT_TRUE(s.coupling_dropped());
  EXPECT_EQ(s.level(), Reaction::kStopExo);
  EXPECT_TRUE(s.exo_stopped(1));
  EXPECT_FALSE(s.exo_stopped(0));
  EXPECT_TRUE(s.escalated());
  ASSERT_EQ(s.new_faults().size(), 1u);
  EXPECT_EQ(s.new_faults()[0].kind, FaultKind::kPdoMissing);
  EXPECT_EQ(s.new_faults()[0].exo, 1);
  EXPECT_THAT(s.new_faults()[0].detail, HasSubstr("left knee"));
  EXPECT_EQ(s.latched(1), 1u << static_cast<int>(FaultKind::kPdoMissing));

  // Latched: the same fault again in the next tick is no new record and no escalation.
  s.begin_tick();
  s.check_reading(1, r);
  EXPECT_TRUE(s.new_faults().empty());
  EXPECT_FALSE(s.escalated());

  // A fault on the other exo too: both stopped, level 3.
  devices::X2Reading bad;
  bad.q[2] = std::numeric_limits<double>::quiet_NaN();
  s.check_reading(0, bad);
  EXPECT_EQ(s.level(), Reaction::kStopBoth);
  EXPECT_TRUE(s.exo_stopped(0));
  EXPECT_THAT(s.new_faults()[0].detail, HasSubstr("non-finite joint position"));

  s.clear();
  EXPECT_EQ(s.level(), Reaction::kNone);
  EXPECT_FALSE(s.exo_stopped(0) || s.exo_stopped(1));
  EXPECT_EQ(s.latched_any(), 0u);
}

TEST(Supervisor, NonFiniteCouplingDropsTheCouplingOnly) {
  Supervisor s{SupervisorConfig{}};
  s.begin_tick();
  coupling::CouplingOutput out;
  s.check_coupling(out);
  EXPECT_FALSE(s.coupling_dropped());
  out.tau_b[3] = std::numeric_limits<double>::infinity();
  s.check_coupling(out);
  EXPECT_EQ(s.level(), Reaction::kDropCoupling);
  EXPECT_FALSE(s.exo_stopped(0) || s.exo_stopped(1));
}

TEST(Supervisor, DeviceEventsMapToFaults) {
  Supervisor s{SupervisorConfig{}};
  s.begin_tick();
  devices::X2Event e;
  e.kind = devices::X2EventKind::DriveStateChanged;  // routine
  s.check_device_event(0, e);
  EXPECT_EQ(s.level(), Reaction::kNone);
  e.kind = devices::X2EventKind::Emergency;
  e.node = 3;
  e.role = devices::NodeRole::Drive;
  e.code = 0x2310;
  s.check_device_event(0, e);
  EXPECT_EQ(s.level(), Reaction::kStopExo);
  EXPECT_TRUE(s.exo_stopped(0));
  EXPECT_THAT(s.new_faults()[0].detail, HasSubstr("EMCY 0x2310"));
  e.kind = devices::X2EventKind::BusStateChanged;
  e.bus_state = can::BusState::BusOff;
  s.check_device_event(1, e);
  EXPECT_EQ(s.level(), Reaction::kStopBoth);
  EXPECT_EQ(s.new_faults()[1].kind, FaultKind::kBusOff);
}

TEST(Supervisor, DyadFaultsStopBoth) {
  Supervisor s{SupervisorConfig{}};
  s.begin_tick();
  s.raise(FaultKind::kLogFailure, kBothExos, "disk full");
  EXPECT_EQ(s.level(), Reaction::kStopBoth);
  EXPECT_TRUE(s.exo_stopped(0) && s.exo_stopped(1));
  EXPECT_STREQ(s.new_faults()[0].detail, "disk full");
}

// ---------------------------------------------------------------------------------------------
// The supervisor's checks, one by one (exodyad-safety(7)).

constexpr double kDt = 0.003;  // s, one tick (the values below are derived from it)

// A reading with every slot fresh, the joints at rest in the middle of their range.
devices::X2Reading fresh_reading() {
  devices::X2Reading r;
  r.expected_mask = 0xFFFF;
  r.missing_mask = 0;
  r.q = {0.3, 0.5, 0.3, 0.5};
  return r;
}

std::uint32_t bit(FaultKind k) { return 1u << static_cast<int>(k); }

TEST(SupervisorHandle, EstopStopsBothAlwaysDeadManStopsItsExoOnlyWithTorqueOn) {
  Supervisor s{SupervisorConfig{}};
  devices::X2Reading r = fresh_reading();
  r.dead_man_held = false;
  s.begin_tick(0);
  s.check_handle(0, r, /*armed=*/false);  // torque off: no fault, but the condition is known
  EXPECT_EQ(s.level(), Reaction::kNone);
  EXPECT_EQ(s.conditions(0), bit(FaultKind::kDeadMan));
  char why[160] = {};
  const char* const names[kExos] = {"A", "B"};
  EXPECT_TRUE(s.condition_holds(why, sizeof why, names));
  EXPECT_THAT(why, HasSubstr("exo A: dead_man still holds"));
  s.check_handle(0, r, /*armed=*/true);
  EXPECT_EQ(s.level(), Reaction::kStopExo);
  EXPECT_TRUE(s.exo_stopped(0));
  EXPECT_FALSE(s.exo_stopped(1));
  EXPECT_THAT(s.new_faults()[0].detail, HasSubstr("dead-man switch (green button) released"));

  Supervisor t{SupervisorConfig{}};
  devices::X2Reading e = fresh_reading();
  e.estop_pressed = true;
  t.begin_tick(0);
  t.check_handle(1, e, /*armed=*/false);
  EXPECT_EQ(t.level(), Reaction::kStopBoth);
  EXPECT_TRUE(t.exo_stopped(0) && t.exo_stopped(1));
  EXPECT_EQ(t.latched(1), bit(FaultKind::kEmergencyStop));
  // Released again: the condition is gone, the fault stays latched until clear().
  e.estop_pressed = false;
  t.begin_tick(kDt);
  t.check_handle(1, e, false);
  EXPECT_EQ(t.conditions(1), 0u);
  EXPECT_FALSE(t.condition_holds(why, sizeof why, names));
  EXPECT_EQ(t.level(), Reaction::kStopBoth);
}

TEST(SupervisorStrain, SaturationNeedsTheConfiguredRunOfSamples) {
  SupervisorConfig c;  // 140 Nm, 3 samples
  Supervisor s{c};
  devices::X2Reading r = fresh_reading();
  r.tau_strain[2] = -c.strain_saturation;  // at the range counts (>=), either sign
  for (std::uint32_t k = 1; k < c.strain_saturation_samples; ++k) {
    s.begin_tick(k * kDt);
    r.strain_raw[2] = static_cast<std::int32_t>(k);  // not frozen: saturation alone
    s.check_strain_gauges(0, r);
    ASSERT_EQ(s.level(), Reaction::kNone) << k;
  }
  // A sample below the range restarts the count.
  r.tau_strain[2] = -c.strain_saturation + 0.5;
  s.begin_tick(1);
  s.check_strain_gauges(0, r);
  r.tau_strain[2] = -c.strain_saturation;
  for (std::uint32_t k = 1; k <= c.strain_saturation_samples; ++k) {
    s.begin_tick(1 + k * kDt);
    s.check_strain_gauges(0, r);
    EXPECT_EQ(s.level() == Reaction::kNone, k < c.strain_saturation_samples) << k;
  }
  EXPECT_EQ(s.latched(0), bit(FaultKind::kStrainSaturated));
  EXPECT_TRUE(s.exo_stopped(0));
  EXPECT_THAT(s.new_faults()[0].detail, HasSubstr("strain gauge, right hip reads -140.0 Nm"));
  EXPECT_EQ(s.conditions(0), bit(FaultKind::kStrainSaturated));
}

TEST(SupervisorStrain, StuckMeansFrozenForTheTimeWhileTheJointMoves) {
  SupervisorConfig c;  // 0.1 s, 0.05 rad
  // Frozen raw value, joint still: a quiet gauge on a still joint is no evidence.
  {
    Supervisor s{c};
    devices::X2Reading r = fresh_reading();
    for (int k = 0; k < 200; ++k) {
      s.begin_tick(k * kDt);
      s.check_strain_gauges(1, r);
    }
    EXPECT_EQ(s.level(), Reaction::kNone);
  }
  // A live gauge (the raw value changes every few samples) on a moving joint: no fault.
  {
    Supervisor s{c};
    devices::X2Reading r = fresh_reading();
    for (int k = 0; k < 200; ++k) {
      s.begin_tick(k * kDt);
      r.q[1] = 0.5 + 2.0 * k * kDt;  // 2 rad/s
      r.strain_raw[1] = 1500 + k / 3;
      s.check_strain_gauges(1, r);
    }
    EXPECT_EQ(s.level(), Reaction::kNone);
  }
  // Frozen while the knee moves at 1 rad/s: 0.05 rad after 0.05 s, the 0.1 s of the time bound
  // decide. First seen at t = 0, the fault on the first sample with t >= 0.1 s.
  Supervisor s{c};
  devices::X2Reading r = fresh_reading();
  r.strain_raw[1] = 1234;
  int fault_at = -1;
  for (int k = 0; k < 100 && fault_at < 0; ++k) {
    s.begin_tick(k * kDt);
    r.q[1] = 0.5 + 1.0 * k * kDt;
    s.check_strain_gauges(1, r);
    if (s.level() != Reaction::kNone) fault_at = k;
  }
  EXPECT_EQ(fault_at, static_cast<int>(std::ceil(c.strain_stuck_time / kDt - 1e-9)));
  EXPECT_EQ(s.latched(1), bit(FaultKind::kStrainStuck));
  EXPECT_THAT(s.new_faults()[0].detail, HasSubstr("strain gauge, left knee stuck at raw 1234"));
  // A missing sample does not restart the run, and a stale slot is not looked at.
  r.missing_mask = 1u << (devices::kSlotStrain + 1);
  r.strain_raw[1] = 99;
  s.begin_tick(1);
  s.check_strain_gauges(1, r);
  EXPECT_EQ(s.conditions(1), bit(FaultKind::kStrainStuck));
}

TEST(SupervisorStrain, ASaturatedGaugeIsNamedSaturatedNotStuck) {
  SupervisorConfig c;
  Supervisor s{c};
  devices::X2Reading r = fresh_reading();
  r.tau_strain[0] = 150;
  r.strain_raw[0] = 1963;
  for (int k = 0; k < 100; ++k) {
    s.begin_tick(k * kDt);
    r.q[0] = 0.3 + 1.0 * k * kDt;
    s.check_strain_gauges(0, r);
  }
  EXPECT_EQ(s.latched(0), bit(FaultKind::kStrainSaturated));
}

TEST(SupervisorJointState, MeasuredStateTripsBeyondTheLimitsPlusMargins) {
  SupervisorConfig c;
  control::JointLimits lim;
  lim.torque_max.setConstant(60);
  lim.velocity_max.setConstant(3);
  lim.power_max.setConstant(90);
  const model::Vec4 none = model::Vec4::Zero();
  // Just inside each trip value: nothing. Values from the margins by hand:
  // torque 60 * 1.1 = 66 Nm, velocity 3 * 2 = 6 rad/s, power 90 * 2 = 180 W, hip range
  // [-0.698 - 0.1, 2.094 + 0.1] rad.
  devices::X2Reading r = fresh_reading();
  r.tau_motor = {65.9, 0, 0, 0};
  r.qd = {0, 5.99, 0, 0};
  r.q = {-0.79, 0.5, 2.19, 0.5};
  Supervisor s{c};
  s.begin_tick(0);
  s.check_joint_state(0, r, lim, none, true);
  EXPECT_EQ(s.level(), Reaction::kNone);

  const auto trip = [&](devices::X2Reading bad, FaultKind kind, const char* text) {
    Supervisor t{c};
    t.begin_tick(0);
    t.check_joint_state(1, bad, lim, none, /*armed=*/false);
    EXPECT_EQ(t.level(), Reaction::kNone) << text << ": only with torque on";
    t.check_joint_state(1, bad, lim, none, true);
    EXPECT_EQ(t.latched(1), bit(kind)) << text;
    EXPECT_EQ(t.level(), Reaction::kStopExo) << text;
    if (!t.new_faults().empty()) {
      EXPECT_THAT(t.new_faults()[0].detail, HasSubstr(text));
    }
    // A stale sample is not judged.
    Supervisor u{c};
    bad.missing_mask = 0xFF;  // every drive slot
    u.check_joint_state(1, bad, lim, none, true);
    EXPECT_EQ(u.level(), Reaction::kNone) << text << ": stale";
  };
  devices::X2Reading t = r;
  t.tau_motor[0] = -66.1;
  trip(t, FaultKind::kTorqueLimit, "left hip: measured motor torque -66.1 Nm beyond 66.0 Nm");
  t = r;
  t.qd[3] = 6.01;
  trip(t, FaultKind::kVelocityLimit, "right knee: velocity 6.01 rad/s beyond 6.00 rad/s");
  t = r;
  t.q[2] = 2.2;
  trip(t, FaultKind::kRangeLimit, "right hip: angle 2.200 rad outside");
  t = r;
  t.tau_motor[1] = 40;
  t.qd[1] = -4.6;  // 184 W
  trip(t, FaultKind::kPowerLimit, "left knee: measured power 184 W beyond 180 W");

  // The drives follow the previous tick's command, also one that a tightening of the limits
  // between the two ticks put beyond the new limit.
  Supervisor v{c};
  devices::X2Reading prev = r;
  prev.tau_motor[0] = 70;
  v.check_joint_state(0, prev, lim, model::Vec4(70, 0, 0, 0), true);
  EXPECT_EQ(v.level(), Reaction::kNone);
}

TEST(SupervisorCommands, CommandsAreHeldToTheLimitsWithoutMargin) {
  Supervisor s{SupervisorConfig{}};
  control::JointLimits lim;
  lim.torque_max.setConstant(50);
  lim.power_max.setConstant(95);
  s.begin_tick(0);
  s.check_command(0, model::Vec4(50, -50, 0, 0), model::Vec4(50, -50, 0, 0),
                  model::Vec4(1.9, 1.9, 0, 0), lim, kDt);  // 95 W
  EXPECT_EQ(s.level(), Reaction::kNone);
  s.check_command(0, model::Vec4(0, 0, 50.001, 0), model::Vec4(0, 0, 50, 0), model::Vec4::Zero(),
                  lim, kDt);
  EXPECT_EQ(s.latched(0), bit(FaultKind::kTorqueLimit));
  EXPECT_THAT(s.new_faults()[0].detail, HasSubstr("right hip: motor torque command 50.00 Nm"));
  Supervisor p{SupervisorConfig{}};
  p.check_command(1, model::Vec4(0, 0, 0, 40), model::Vec4(0, 0, 0, 40), model::Vec4(0, 0, 0, -2.4),
                  lim, kDt);  // 96 W
  EXPECT_EQ(p.latched(1), bit(FaultKind::kPowerLimit));
  EXPECT_TRUE(p.exo_stopped(1));
}

// The rate: one step of torque_rate_max dt from the command written before, or further only as
// far as it takes to come back into a torque and power box that shrank (WECC's rule).
TEST(SupervisorCommands, TheCommandMovesAtMostOneRateStepPerTick) {
  control::JointLimits lim;
  lim.torque_max.setConstant(70);
  lim.power_max.setConstant(95);
  lim.torque_rate_max.setConstant(4000);  // 12 Nm per 3 ms
  const model::Vec4 still = model::Vec4::Zero();
  Supervisor ok{SupervisorConfig{}};
  ok.check_command(0, model::Vec4(12, -12, 0, 0), model::Vec4::Zero(), still, lim, kDt);
  // At 2 rad/s the power box is 47.5 Nm: from 65 Nm the command may drop to it at once.
  ok.check_command(0, model::Vec4(47.5, 0, 0, 0), model::Vec4(65, 0, 0, 0), model::Vec4(2, 0, 0, 0),
                   lim, kDt);
  EXPECT_EQ(ok.level(), Reaction::kNone);
  Supervisor fast{SupervisorConfig{}};
  fast.check_command(1, model::Vec4(0, 12.01, 0, 0), model::Vec4::Zero(), still, lim, kDt);
  EXPECT_EQ(fast.latched(1), bit(FaultKind::kTorqueRate));
  EXPECT_TRUE(fast.exo_stopped(1));
  EXPECT_THAT(fast.new_faults()[0].detail,
              HasSubstr("left knee: motor torque command moved 12.01"));
  // Back into the shrunk box, but beyond it on the other side: too far.
  Supervisor over{SupervisorConfig{}};
  over.check_command(0, model::Vec4(20, 0, 0, 0), model::Vec4(65, 0, 0, 0), model::Vec4(2, 0, 0, 0),
                     lim, kDt);
  EXPECT_EQ(over.latched(0), bit(FaultKind::kTorqueRate));
}

TEST(SupervisorTilt, PitchAndRateBeyondTheLimitsWithTorqueOn) {
  SupervisorConfig c;  // 0.5 rad, 1.5 rad/s
  control::ExoState st;
  st.q[0] = -0.51;
  Supervisor s{c};
  s.check_tilt(0, st, /*armed=*/false);
  EXPECT_EQ(s.level(), Reaction::kNone);
  EXPECT_EQ(s.conditions(0), bit(FaultKind::kTilt));
  s.check_tilt(0, st, true);
  EXPECT_EQ(s.latched(0), bit(FaultKind::kTilt));
  EXPECT_TRUE(s.exo_stopped(0));
  control::ExoState falling;
  falling.q[0] = 0.2;
  falling.qd[0] = 1.6;
  Supervisor t{c};
  t.check_tilt(1, falling, true);
  EXPECT_EQ(t.latched(1), bit(FaultKind::kTiltRate));
  EXPECT_THAT(t.new_faults()[0].detail, HasSubstr("pitch rate 1.60 rad/s beyond 1.50"));
  falling.qd[0] = 1.4;
  Supervisor u{c};
  u.check_tilt(1, falling, true);
  EXPECT_EQ(u.level(), Reaction::kNone);
}

TEST(SupervisorInteraction, BeyondTheCouplingLimitDropsTheCouplingOnly) {
  coupling::CouplingLimits lim;  // 39 Nm per joint by default
  coupling::CouplingOutput out;
  out.tau_a << 0, 39, -39, 0, 0;
  out.tau_b << 0, -39, 39, 0, 0;
  Supervisor s{SupervisorConfig{}};
  s.check_interaction(out, lim);
  EXPECT_EQ(s.level(), Reaction::kNone);
  lim.torque_limit_b[4] = 20;  // tightened
  out.tau_b[4] = 20.5;
  s.check_interaction(out, lim);
  EXPECT_EQ(s.level(), Reaction::kDropCoupling);
  EXPECT_FALSE(s.exo_stopped(0) || s.exo_stopped(1));
  EXPECT_EQ(s.latched_any(), bit(FaultKind::kInteractionLimit));
  EXPECT_THAT(s.new_faults()[0].detail, HasSubstr("exo B, coordinate 4: 20.5 Nm beyond 20.0"));
}

// A level-1 drop fades the last rendered torques linearly to zero within drop_ramp_time, the
// tick of the fault included; a level-2 fault during the fade cuts it at once.
TEST(SupervisorFade, LevelOneFadesOutWithinTheBoundAndHigherLevelsCut) {
  SupervisorConfig c;
  c.drop_ramp_time = 0.03;  // 10 ticks of 3 ms
  Supervisor s{c};
  const model::Vec5 a = (model::Vec5() << 0, 10, -20, 0, 0).finished();
  const model::Vec5 b = -a;
  s.begin_tick(0);
  s.note_rendered(a, b);
  EXPECT_EQ(s.drop_torque(0, kDt), model::Vec5::Zero());  // no fault: nothing to fade
  s.begin_tick(kDt);
  s.raise(FaultKind::kOverrun, kBothExos, "test");
  ASSERT_EQ(s.level(), Reaction::kDropCoupling);
  for (int k = 0; k <= 10; ++k) {
    s.begin_tick(kDt + k * kDt);
    const double expected = 1.0 - (k + 1) / 10.0;  // 0.9, 0.8, ..., 0 at the 10th tick
    const model::Vec5 d0 = s.drop_torque(0, kDt), d1 = s.drop_torque(1, kDt);
    EXPECT_NEAR(d0[2], -20 * std::max(expected, 0.0), 1e-9) << k;
    EXPECT_NEAR(d1[1], -10 * std::max(expected, 0.0), 1e-9) << k;
    s.note_rendered(d0, d1);
  }
  EXPECT_FALSE(s.drop_fading());

  Supervisor t{c};
  t.begin_tick(0);
  t.note_rendered(a, b);
  t.raise(FaultKind::kInteractionLimit, kBothExos, "test");
  t.begin_tick(kDt);
  EXPECT_NE(t.drop_torque(1, kDt), model::Vec5::Zero());
  t.raise(FaultKind::kDeadMan, 1, "test");
  EXPECT_EQ(t.level(), Reaction::kStopExo);
  EXPECT_EQ(t.drop_torque(0, kDt), model::Vec5::Zero());
  EXPECT_EQ(t.drop_torque(1, kDt), model::Vec5::Zero());
  t.clear();
  EXPECT_EQ(t.drop_torque(0, kDt), model::Vec5::Zero());
}

TEST(SupervisorOverruns, MoreThanTheAllowedNumberWithinTheWindow) {
  SupervisorConfig c;  // at most 3 within 1 s
  ClockStats stats;
  stats.overruns = 7;  // before supervision began (start-up): not counted
  Supervisor s{c};
  s.begin_tick(0);
  s.check_overruns(stats);
  // 3 overruns at 0.05, 0.1, 0.15 s: allowed. A 4th at 1.1 s: the 4 span 1.05 s, allowed.
  for (int k = 1; k <= 3; ++k) {
    s.begin_tick(0.05 * k);
    ++stats.overruns;
    s.check_overruns(stats);
  }
  s.begin_tick(1.1);
  ++stats.overruns;
  s.check_overruns(stats);
  EXPECT_EQ(s.level(), Reaction::kNone);
  // Two at once at 1.14 s: the 5th makes (0.1, 0.15, 1.1, 1.14), 1.04 s; the 6th
  // (0.15, 1.1, 1.14, 1.14), 0.99 s: a fault.
  s.begin_tick(1.14);
  stats.overruns += 2;
  s.check_overruns(stats);
  EXPECT_EQ(s.level(), Reaction::kDropCoupling);
  EXPECT_EQ(s.latched_any(), bit(FaultKind::kOverrun));
  EXPECT_THAT(s.new_faults()[0].detail, HasSubstr("4 loop overruns within 1 s"));

  c.max_overruns = 0;  // none allowed
  Supervisor z{c};
  z.check_overruns(ClockStats{});
  ClockStats one;
  one.overruns = 1;
  z.begin_tick(5);
  z.check_overruns(one);
  EXPECT_EQ(z.level(), Reaction::kDropCoupling);
}

TEST(SupervisorConfigFields, BadValuesAreNamed) {
  const auto error_of = [](const std::function<void(SupervisorConfig&)>& edit) {
    DyadConfig d = backends::simulated_dyad_defaults(EXODYAD_SOURCE_DIR "/hw/x2.urdf");
    edit(d.supervisor);
    try {
      d.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error_of([](SupervisorConfig&) {}), "");
  EXPECT_THAT(error_of([](SupervisorConfig& s) { s.drop_ramp_time = 0; }),
              HasSubstr("supervisor.drop_ramp_time: must be in (0, 1] s (got 0)"));
  EXPECT_THAT(error_of([](SupervisorConfig& s) { s.velocity_margin = -0.1; }),
              HasSubstr("supervisor.velocity_margin: must be >= 0"));
  EXPECT_THAT(error_of([](SupervisorConfig& s) { s.range_margin = NAN; }),
              HasSubstr("supervisor.range_margin"));
  EXPECT_THAT(error_of([](SupervisorConfig& s) { s.tilt_max = 0; }),
              HasSubstr("supervisor.tilt_max: must be > 0 rad"));
  EXPECT_THAT(error_of([](SupervisorConfig& s) { s.strain_saturation_samples = 0; }),
              HasSubstr("supervisor.strain_saturation_samples: must be >= 1"));
  EXPECT_THAT(error_of([](SupervisorConfig& s) { s.max_overruns = 32; }),
              HasSubstr("supervisor.max_overruns: must be in 0..31 (got 32)"));
  // inf turns a limit off.
  EXPECT_EQ(error_of([](SupervisorConfig& s) { s.tilt_rate_max = INFINITY; }), "");
}

}  // namespace
}  // namespace exodyad::engine
