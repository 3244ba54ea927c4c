// Fault injection (exodyad-safety(7)): every single fault, injected into the simulated dyad during
// a coupled trial (hard joint coupling, stepped clock), ends in a safe state for both users with
// the log intact. Each test asserts the reaction level, the time to reach it (the partner
// decoupled in the same tick, the faulty exo safe within 3 ticks), no torque above the limits at
// any time (every log row and every tick at the simulated drives) and a complete log with the
// fault in events.csv. Detection times are bounded from the configuration, by hand.
#include <limits>

#include "can/virtual_bus.hpp"
#include "test_faults_support.hpp"

namespace exodyad::engine::testing {
namespace {

using ::testing::HasSubstr;

std::string ticks(int n, double period) {
  char b[64];
  std::snprintf(b, sizeof b, "%d ticks (%.0f ms)", n, n * period * 1e3);
  return b;
}

// Runs until the fault, checks the reaction and the log; returns the detection time in ticks
// (from the first tick after the injection, 1 = that tick).
struct Outcome {
  int fault_index = -1;
  int detected_after = -1;  // ticks
  int safe_after = -1;      // ticks after the fault tick
};
Outcome expect_fault(FaultSession& f, double timeout, Reaction level, int faulty, FaultKind kind,
                     const char* what) {
  Outcome o;
  const int injected = static_cast<int>(f.trace.size());
  o.fault_index = f.run_until_fault(timeout);
  EXPECT_GE(o.fault_index, 0) << what << ": no fault within " << timeout << " s";
  if (o.fault_index < 0) return o;
  o.detected_after = o.fault_index - injected + 1;
  f.run(0.5);  // the reaction holds
  o.safe_after = expect_reaction(f, o.fault_index, level, faulty, kind);
  const Snapshot& s = f.trace.back().s;
  EXPECT_EQ(s.level, level) << "latched";
  report(std::string(what) + ": detected after",
         ticks(o.detected_after, f.period()) + ", partner decoupled in the same tick, faulty " +
             "exo safe at its drives after " + std::to_string(o.safe_after) + " ticks");
  return o;
}

void finish_and_check_log(FaultSession& f, const Outcome& o, FaultKind kind, int faulty,
                          Reaction level) {
  if (o.fault_index < 0) return;
  const std::int64_t fault_tick = f.trace[o.fault_index].s.tick;
  f.finish();
  expect_complete_log(f, fault_tick, kind, faulty, level);
}

TEST(Faults, NodeHeartbeatLossStopsThatExo) {
  FaultSession f;
  f.start_coupled_trial();
  const devices::X2Config& hw = f.config().exo[1].hw;
  f.dyad().nodes(1).suppress_heartbeat(hw.drive_nodes[2], true);
  const Outcome o = expect_fault(f, 1.0, Reaction::kStopExo, 1, FaultKind::kHeartbeatLost,
                                 "heartbeat loss (B, right hip drive)");
  // The master declares the loss after its consumer time since the last heartbeat, which came
  // at most one producer period before the suppression: within [150 - 50, 150] ms + a tick.
  const double t = o.detected_after * f.period() * 1e3;
  EXPECT_GE(t, hw.heartbeat.master_consumer_ms - hw.heartbeat.node_period_ms - 3.1);
  EXPECT_LE(t, hw.heartbeat.master_consumer_ms + 2 * 3.1);
  finish_and_check_log(f, o, FaultKind::kHeartbeatLost, 1, Reaction::kStopExo);
  EXPECT_THAT(f.find_event(log::EventKind::Fault, -1, "heartbeat_lost")->text,
              HasSubstr("node 3 (drive) heartbeat lost"));
}

TEST(Faults, DriveEmcyStopsThatExo) {
  FaultSession f;
  f.start_coupled_trial();
  f.dyad().nodes(0).raise_emcy(f.config().exo[0].hw.drive_nodes[1], 0x2310, 0x03);
  const Outcome o = expect_fault(f, 0.1, Reaction::kStopExo, 0, FaultKind::kEmergency,
                                 "drive EMCY (A, left knee)");
  EXPECT_LE(o.detected_after, 2);  // the EMCY arrives with the next SYNC's frames
  // A's drives were disabled: Switched On at the slaves within 3 ticks; B's stay enabled.
  for (int j = 0; j < 4; ++j) {
    EXPECT_EQ(f.trace[o.fault_index + 3].drives[0][j], canopen::Cia402State::SwitchedOn) << j;
    EXPECT_EQ(f.trace[o.fault_index + 3].drives[1][j], canopen::Cia402State::OperationEnabled);
  }
  finish_and_check_log(f, o, FaultKind::kEmergency, 0, Reaction::kStopExo);
  EXPECT_THAT(f.find_event(log::EventKind::Fault, -1, "emergency")->text,
              HasSubstr("node 2 (drive) EMCY 0x2310"));
}

TEST(Faults, DriveFaultStopsThatExo) {
  FaultSession f;
  f.start_coupled_trial();
  f.dyad().nodes(1).raise_drive_fault(3, 0x4310);  // B's right knee: EMCY, then Fault
  const Outcome o = expect_fault(f, 0.1, Reaction::kStopExo, 1, FaultKind::kEmergency,
                                 "drive fault (B, right knee)");
  EXPECT_LE(o.detected_after, 2);
  EXPECT_EQ(f.trace[o.fault_index + 1].drives[1][3], canopen::Cia402State::Fault);
  finish_and_check_log(f, o, FaultKind::kEmergency, 1, Reaction::kStopExo);
  EXPECT_NE(f.find_event(log::EventKind::Fault, -1, "drive_fault: drive right knee"), nullptr);
}

// Bus-off of the master's channel to B: nothing reaches B's drives any more, so besides the
// engine's own reaction (B stopped, A decoupled in the same tick) B's drives must stop by
// themselves: their heartbeat consumer times out on the master's silence.
TEST(Faults, BusOffStopsThatExoAndItsDrivesStopByThemselves) {
  FaultSession f;
  f.start_coupled_trial();
  f.poll_nodes(true);
  auto& endpoint = dynamic_cast<can::VirtualBus::Endpoint&>(EngineTester::main_bus(f.engine(), 1));
  endpoint.inject_state(can::BusState::BusOff);
  const int injected = static_cast<int>(f.trace.size());
  const int k = f.run_until_fault(0.1);
  ASSERT_GE(k, 0);
  EXPECT_LE(k - injected + 1, 1);  // seen at the next read
  const Snapshot& s = f.trace[k].s;
  EXPECT_EQ(s.level, Reaction::kStopExo);
  EXPECT_NE(s.exo[1].faults & bit(FaultKind::kBusOff), 0u);
  EXPECT_TRUE(s.exo[1].stopped);
  EXPECT_TRUE(all_zero(s.exo[1].motor_torque));
  EXPECT_TRUE(all_zero(s.exo[0].tau_int_desired));  // A decoupled in the same tick
  EXPECT_EQ(s.exo[0].torque, TorqueState::kEnabled);
  report("bus-off (B): detected after", ticks(k - injected + 1, f.period()));
  // B's drives: Fault within the consumer time (150 ms) of the last heartbeat that reached them.
  const int consumer_ticks = static_cast<int>(
      std::ceil(f.config().exo[1].hw.heartbeat.drive_consumer_ms * 1e-3 / f.period()));
  int faulted = -1;
  for (int n = 0; n < 2 * consumer_ticks && faulted < 0; ++n) {
    f.tick();
    bool all = true;
    for (canopen::Cia402State d : f.trace.back().drives[1])
      all = all && d == canopen::Cia402State::Fault;
    if (all) faulted = static_cast<int>(f.trace.size()) - injected;
  }
  ASSERT_GE(faulted, 0) << "B's drives did not reach Fault by themselves";
  EXPECT_LE(faulted, consumer_ticks + 1);
  report("bus-off (B): B's drives in Fault by their heartbeat consumer after",
         ticks(faulted, f.period()));
  for (canopen::Cia402State d : f.trace.back().drives[0])
    EXPECT_EQ(d, canopen::Cia402State::OperationEnabled);  // A goes on
  // The fault condition holds while the channel is off: recovery is refused.
  ASSERT_TRUE(f.engine().clear_faults());
  f.tick();
  EXPECT_EQ(f.trace.back().s.level, Reaction::kStopExo);
  endpoint.inject_state(can::BusState::ErrorActive);
  f.poll_nodes(false);
  f.run(0.2);
  const Outcome o{k, 1, 0};
  finish_and_check_log(f, o, FaultKind::kBusOff, 1, Reaction::kStopExo);
  EXPECT_NE(f.find_event(log::EventKind::Info, -1, "command clear_faults refused: exo B: "),
            nullptr);
}

// 1 % of every frame of both exos lost at random (seeded): tolerated and counted, never a
// fault; the estimate holds on the ticks a PDO is missing, and the trial's summary says how many.
TEST(Faults, OnePercentRandomFrameLossIsToleratedAndCounted) {
  FaultSession f;
  f.start_coupled_trial();
  const Snapshot before = f.trace.back().s;
  for (int i = 0; i < kExos; ++i) f.dyad().nodes(i).set_random_frame_loss(0.01);
  const double seconds = 20;
  f.run(seconds);
  const Snapshot& s = f.trace.back().s;
  EXPECT_EQ(s.faults, 0u);
  EXPECT_EQ(s.level, Reaction::kNone);
  EXPECT_TRUE(s.coupling_active);
  const double slot_ticks = 16.0 * seconds / f.period();
  for (int i = 0; i < kExos; ++i) {
    const double missed = static_cast<double>(s.exo[i].missing_total - before.exo[i].missing_total);
    // At least one frame per slot and tick at 1 %: about 1 % of the slot-ticks, more for the
    // IMU's multi-frame reply.
    EXPECT_GT(missed, 0.005 * slot_ticks) << i;
    EXPECT_LT(missed, 0.03 * slot_ticks) << i;
    EXPECT_GT(s.exo[i].held_ticks, before.exo[i].held_ticks) << i;
    report("1 % random frame loss, exo " + std::to_string(i),
           std::to_string(static_cast<long>(missed)) + " slot-ticks missed in " +
               std::to_string(static_cast<long>(seconds / f.period())) + " ticks, no fault");
  }
  for (int i = 0; i < kExos; ++i) f.dyad().nodes(i).set_random_frame_loss(0);
  f.finish();
  const log::Event* summary = f.find_event(log::EventKind::Info, -1, "trial 1: PDO slot-ticks");
  ASSERT_NE(summary, nullptr);
  char expected[64];
  std::snprintf(expected, sizeof expected, "missing A %llu, B %llu",
                static_cast<unsigned long long>(f.trace.back().s.exo[0].missing_total -
                                                f.trace.front().s.exo[0].missing_total),
                static_cast<unsigned long long>(f.trace.back().s.exo[1].missing_total -
                                                f.trace.front().s.exo[1].missing_total));
  EXPECT_THAT(summary->text, HasSubstr(expected));
  for (const log::Event& e : f.events) EXPECT_NE(e.kind, log::EventKind::Fault) << e.text;
}

// A lost frame must not disturb the estimate: the estimator skips the tick whose measurement is
// incomplete, and its next step spans both ticks. Measured by the velocity estimate of the joint
// whose drive frames were lost, against the drive's own velocity, right after each loss and on
// ordinary ticks: no worse after a loss than the worst ordinary tick (with a factor of 2).
TEST(Faults, LostFramesLeaveTheEstimateOnTrack) {
  FaultSession f;
  f.start_coupled_trial();
  const auto knee = f.config().exo[0].hw.drive_nodes[1];  // A's left knee drive
  double after_loss = 0, ordinary = 0;
  for (int n = 0; n < 150; ++n) {
    f.dyad().nodes(0).lose_frames(1, knee);
    f.tick(2);  // the lost one (held), then the first complete one
    const TickRecord& t = f.trace.back();
    ASSERT_TRUE(f.trace[f.trace.size() - 2].s.exo[0].state_held);
    ASSERT_FALSE(t.s.exo[0].state_held);
    after_loss = std::max(after_loss, std::abs(t.s.exo[0].qd[2] - t.drive_qd[0][1]));
    for (int k = 0; k < 8; ++k) {
      f.tick();
      const TickRecord& o = f.trace.back();
      ordinary = std::max(ordinary, std::abs(o.s.exo[0].qd[2] - o.drive_qd[0][1]));
    }
  }
  EXPECT_EQ(f.trace.back().s.faults, 0u);
  EXPECT_LE(after_loss, 2 * ordinary) << "ordinary ticks: " << ordinary << " rad/s";
  report("one lost drive frame every 10 ticks, 150 times: knee velocity estimate off the drive's",
         "by at most " + std::to_string(after_loss) + " rad/s after a loss, " +
             std::to_string(ordinary) + " rad/s on ordinary ticks");
}

TEST(Faults, BurstLossIsAFault) {
  FaultSession f;
  f.start_coupled_trial();
  f.dyad().nodes(0).lose_frames(30);  // every frame of A for 30 ticks
  const Outcome o = expect_fault(f, 0.5, Reaction::kStopExo, 0, FaultKind::kPdoMissing,
                                 "burst loss (A, all nodes)");
  // Missing on max_missing_cycles ticks is tolerated; the next one is the fault.
  EXPECT_EQ(o.detected_after, static_cast<int>(f.config().exo[0].hw.max_missing_cycles) + 1);
  finish_and_check_log(f, o, FaultKind::kPdoMissing, 0, Reaction::kStopExo);
}

TEST(Faults, StuckStrainGaugeStopsThatExo) {
  FaultSession f;
  f.start_coupled_trial();
  f.dyad().exo(0).stick_strain_gauge(1);  // A's left knee
  const SupervisorConfig& c = f.config().supervisor;
  const Outcome o =
      expect_fault(f, 3.0, Reaction::kStopExo, 0, FaultKind::kStrainStuck, "stuck strain gauge");
  // Not before the gauge was frozen for strain_stuck_time; within a stride (the knee moves in
  // swing) after that.
  EXPECT_GE(o.detected_after, static_cast<int>(c.strain_stuck_time / f.period()));
  EXPECT_LE(o.detected_after * f.period(), c.strain_stuck_time + 1.5);
  finish_and_check_log(f, o, FaultKind::kStrainStuck, 0, Reaction::kStopExo);
  EXPECT_NE(f.find_event(log::EventKind::Fault, -1, "strain_stuck: strain gauge, left knee stuck"),
            nullptr);
}

TEST(Faults, SaturatedStrainGaugeStopsThatExo) {
  FaultSession f;
  f.start_coupled_trial();
  f.dyad().exo(1).saturate_strain_gauge(2, false);  // B's right hip at -150 Nm
  const SupervisorConfig& c = f.config().supervisor;
  const Outcome o = expect_fault(f, 0.5, Reaction::kStopExo, 1, FaultKind::kStrainSaturated,
                                 "saturated strain gauge");
  // The sample of the tick after the injection is the first saturated one.
  EXPECT_LE(o.detected_after, static_cast<int>(c.strain_saturation_samples) + 1);
  EXPECT_GE(o.detected_after, static_cast<int>(c.strain_saturation_samples));
  finish_and_check_log(f, o, FaultKind::kStrainSaturated, 1, Reaction::kStopExo);
}

// A NaN in one reading (what a corrupt IMU float or a broken decode would give): the supervisor
// sees it before any estimate is made from it, in the same tick; one sample is enough, and the
// fault latches after the readings are finite again. The NaN reaches no torque and no log row's
// torque.
class NanProbe final : public TickProbe {
 public:
  void after_read(int exo, devices::X2Reading& r) override {
    if (!armed || exo != 1) return;
    r.qd[2] = std::numeric_limits<double>::quiet_NaN();  // B's right hip velocity, one sample
    armed = false;
  }
  bool armed = false;
};

TEST(Faults, NanInAReadingStopsThatExo) {
  NanProbe probe;
  FaultSession f(sim_config(), &probe);
  f.start_coupled_trial();
  probe.armed = true;
  const Outcome o = expect_fault(f, 0.1, Reaction::kStopExo, 1, FaultKind::kNonFinite,
                                 "NaN velocity in a reading (B, right hip)");
  EXPECT_EQ(o.detected_after, 1);  // in the tick of the sample
  EXPECT_FALSE(probe.armed);
  for (const TickRecord& t : f.trace)
    for (int i = 0; i < kExos; ++i) {
      for (double v : t.s.exo[i].motor_torque) ASSERT_TRUE(std::isfinite(v)) << t.s.tick;
      for (double v : t.s.exo[i].tau_int_desired) ASSERT_TRUE(std::isfinite(v)) << t.s.tick;
    }
  finish_and_check_log(f, o, FaultKind::kNonFinite, 1, Reaction::kStopExo);
  EXPECT_NE(f.find_event(log::EventKind::Fault, -1, "non_finite: non-finite joint velocity"),
            nullptr);
}

// Someone pushes B's backpack forward (a fall in progress): slowly, the pitch crosses tilt_max;
// hard, the pitch rate crosses tilt_rate_max first (the simulated user's balance holds pushes
// up to about 250 Nm).
void tilt_test(double push, FaultKind expected, StopMode mode) {
  DyadConfig config = sim_config();
  config.supervisor.stop_mode = mode;
  FaultSession f(config);
  f.start_coupled_trial();
  f.dyad().exo(1).set_backpack_torque(push);
  const Outcome o = expect_fault(f, 2.0, Reaction::kStopExo, 1, expected,
                                 (std::string("backpack push ") + std::to_string(int(push)) +
                                  " Nm (B, " + to_string(mode) + ")")
                                     .c_str());
  if (o.fault_index < 0) return;
  EXPECT_EQ(f.trace[o.fault_index].s.exo[1].faults, bit(expected));
  if (mode == StopMode::kDamping) {
    // Damping: B's drives stay enabled and resist motion, -c qd per joint of the measured
    // velocity.
    for (int n = 0; n <= 3; ++n) {
      const TickRecord& t = f.trace[o.fault_index + n];
      EXPECT_EQ(t.s.exo[1].drive_state[0], canopen::Cia402State::OperationEnabled);
      for (int j = 0; j < 4; ++j)
        EXPECT_NEAR(t.s.exo[1].motor_torque[j], -config.supervisor.stop_damping * t.drive_qd[1][j],
                    1e-9)
            << "tick " << n << " joint " << j;
    }
  }
  f.dyad().exo(1).set_backpack_torque(0);
  f.run(1.0);
  finish_and_check_log(f, o, expected, 1, Reaction::kStopExo);
}
TEST(Faults, BackpackTiltStopsThatExo) { tilt_test(400, FaultKind::kTilt, StopMode::kZeroTorque); }
TEST(Faults, FastBackpackTiltStopsThatExoWithDamping) {
  tilt_test(600, FaultKind::kTiltRate, StopMode::kDamping);
}

TEST(Faults, DeadManReleaseStopsThatExo) {
  FaultSession f;
  f.start_coupled_trial();
  f.dyad().exo(0).release_dead_man();
  const Outcome o =
      expect_fault(f, 0.1, Reaction::kStopExo, 0, FaultKind::kDeadMan, "dead-man release (A)");
  EXPECT_LE(o.detected_after, 2);  // the handle's TPDO of the next SYNC
  finish_and_check_log(f, o, FaultKind::kDeadMan, 0, Reaction::kStopExo);
}

TEST(Faults, EstopStopsBoth) {
  FaultSession f;
  f.start_coupled_trial();
  f.dyad().exo(1).press_estop();
  const Outcome o =
      expect_fault(f, 0.1, Reaction::kStopBoth, 1, FaultKind::kEmergencyStop, "e-stop (B)");
  EXPECT_LE(o.detected_after, 2);
  finish_and_check_log(f, o, FaultKind::kEmergencyStop, 1, Reaction::kStopBoth);
}

// What the protocol layer does on a Lua error in a trial (script::EngineHost: the error into
// the log, end_trial, which ramps the coupling out): no fault, both users in transparency
// throughout, a ramp, not a jump, and a complete log.
TEST(Faults, LuaErrorMidTrialRampsOutToTransparency) {
  FaultSession f;
  f.start_coupled_trial();
  Engine& e = f.engine();
  ASSERT_TRUE(e.log_event(log::EventKind::Info,
                          "error: protocols/broken.lua:12: attempt to index a nil value"));
  ASSERT_TRUE(e.end_trial());
  const int start = static_cast<int>(f.trace.size());
  for (int k = 0; k < 1000 && f.engine().snapshot().trial != 0; ++k) f.tick();
  const int end = static_cast<int>(f.trace.size());
  ASSERT_EQ(e.snapshot().trial, 0);
  // K falls from 70 to 0 at the coupling's 50 Nm/rad per s: 1.4 s, by at most 50 dt per tick.
  const double step = 50 * f.period();
  for (int k = start; k < end; ++k) {
    const Snapshot& s = f.trace[k].s;
    EXPECT_EQ(s.faults, 0u);
    for (int i = 0; i < kExos; ++i) EXPECT_EQ(s.exo[i].torque, TorqueState::kEnabled);
    EXPECT_LE(s.exo[0].coupling_k[0], f.trace[k - 1].s.exo[0].coupling_k[0]);
    EXPECT_GE(s.exo[0].coupling_k[0], f.trace[k - 1].s.exo[0].coupling_k[0] - step - 1e-9);
  }
  EXPECT_NEAR((end - start) * f.period(), 70.0 / 50.0, 0.05);
  report("Lua error mid-trial: ramped out to transparency in",
         ticks(end - start, f.period()) + ", no fault");
  f.begin_trial(2, "after", coupling::CouplingSettings{});  // the run goes on
  f.finish();
  ASSERT_NE(f.find_event(log::EventKind::Info, -1, "error: protocols/broken.lua:12"), nullptr);
  ASSERT_FALSE(f.rows.empty());
  for (std::size_t n = 2; n < f.rows.size(); ++n)
    EXPECT_EQ(f.rows[n].tick, f.rows[n - 2].tick + 1) << "a tick is missing from the log";
}

// Operator abort (what Ctrl-C triggers: Engine::request_abort, async-signal-safe): the coupling
// ramps down, then both exos stop; no fault.
TEST(Faults, OperatorAbortRampsDownThenStopsBoth) {
  FaultSession f;
  f.start_coupled_trial();
  f.engine().request_abort();
  const int start = static_cast<int>(f.trace.size());
  int stopped = -1;
  for (int k = 0; k < 2000 && stopped < 0; ++k) {
    f.tick();
    const Snapshot& s = f.trace.back().s;
    if (s.exo[0].torque == TorqueState::kStopped) stopped = static_cast<int>(f.trace.size()) - 1;
  }
  ASSERT_GE(stopped, 0);
  f.tick(3);
  for (int k = start; k < stopped; ++k) {
    const Snapshot& s = f.trace[k].s;
    EXPECT_EQ(s.exo[0].torque, TorqueState::kEnabled);  // rendering while ramping down
    EXPECT_LE(s.exo[1].coupling_k[2], f.trace[k - 1].s.exo[1].coupling_k[2]);
  }
  const Snapshot& s = f.trace[stopped].s;
  EXPECT_EQ(s.exo[1].torque, TorqueState::kStopped);
  EXPECT_EQ(s.level, Reaction::kNone);  // an abort is no fault
  EXPECT_EQ(s.faults, 0u);
  EXPECT_TRUE(all_zero(s.exo[0].coupling_k));
  EXPECT_FALSE(all_zero(f.trace[start].s.exo[0].coupling_k));
  EXPECT_LE((stopped - start) * f.period(), f.config().supervisor.abort_ramp_timeout);
  EXPECT_NEAR((stopped - start) * f.period(), 70.0 / 50.0, 0.05);
  for (int i = 0; i < kExos; ++i) {
    int zero = -1;
    for (int j = 0; j <= 3 && zero < 0; ++j)
      if (f.trace[stopped + j].applied[i].isZero()) zero = j;
    EXPECT_GE(zero, 0) << i;
  }
  report("operator abort: coupling ramped down and both exos stopped after",
         ticks(stopped - start + 1, f.period()));
  f.finish();
  EXPECT_NE(f.find_event(log::EventKind::SafetyReaction, -1, "abort (abort requested)"), nullptr);
  EXPECT_NE(f.find_event(log::EventKind::SafetyReaction, -1,
                         "abort: coupling ramped down, both exos stopped"),
            nullptr);
  for (const log::Event& e : f.events) EXPECT_NE(e.kind, log::EventKind::Fault) << e.text;
  for (const log::TickRow& r : f.rows)
    for (int j = 0; j < 4; ++j) EXPECT_LE(std::abs(r.tau_motor[j]), 70.0 + 1e-9);
}

// A second Ctrl-C during the first one's ramp-down (Engine::request_safe_stop, async-signal-safe):
// the immediate safe stop, both exos in the next tick (operator_stop, level 3), the ramp not
// waited for.
TEST(Faults, SecondCtrlCStopsBothAtOnce) {
  FaultSession f;
  f.start_coupled_trial();
  f.engine().request_abort();
  f.run(0.3);  // ramping down: K at 70 - 50 * 0.3 = 55 Nm/rad
  ASSERT_TRUE(f.trace.back().s.coupling_active);
  ASSERT_NEAR(f.trace.back().s.exo[0].coupling_k[0], 55.0, 0.2);
  f.engine().request_safe_stop();
  const Outcome o = expect_fault(f, 0.1, Reaction::kStopBoth, kBothExos, FaultKind::kOperatorStop,
                                 "second Ctrl-C (safe stop)");
  EXPECT_EQ(o.detected_after, 1);
  finish_and_check_log(f, o, FaultKind::kOperatorStop, kBothExos, Reaction::kStopBoth);
}

// Recovery is explicit, refused while the condition holds, starts from transparency with the
// coupling off, and reuses no setpoint of before the fault: the coupling comes back only when
// set again, ramping in from zero.
TEST(Faults, RecoveryIsExplicitFromTransparencyWithNoOldSetpoint) {
  FaultSession f;
  f.start_coupled_trial();
  Engine& e = f.engine();
  f.dyad().exo(0).release_dead_man();
  ASSERT_GE(f.run_until_fault(0.1), 0);
  f.run(0.5);
  ASSERT_TRUE(e.clear_faults());
  f.tick();
  EXPECT_EQ(f.trace.back().s.level, Reaction::kStopExo) << "refused: the dead-man is released";
  ASSERT_TRUE(e.enable_torque());  // refused too: faults latched
  f.tick();
  EXPECT_EQ(f.trace.back().s.exo[0].torque, TorqueState::kStopped);

  f.dyad().exo(0).set_button(sim::Button::Green, true);
  f.run(0.5);
  // The condition is gone, the fault is not: nothing recovers by itself.
  EXPECT_EQ(f.trace.back().s.level, Reaction::kStopExo);
  EXPECT_EQ(f.trace.back().s.exo[0].torque, TorqueState::kStopped);
  EXPECT_FALSE(f.trace.back().s.coupling_active);
  ASSERT_TRUE(e.clear_faults());
  f.tick();
  Snapshot s = f.trace.back().s;
  EXPECT_EQ(s.level, Reaction::kNone);
  EXPECT_EQ(s.faults, 0u);
  EXPECT_EQ(s.exo[0].torque, TorqueState::kDisabled);  // stopped: torque off until enabled
  EXPECT_EQ(s.exo[1].torque, TorqueState::kEnabled);   // kept transparency
  EXPECT_EQ(s.trial, 1);                               // the trial goes on, uncoupled
  // The trial's coupling (K 70) is not restored, neither now nor after enabling.
  ASSERT_TRUE(e.enable_torque());
  f.run(1.0);
  s = f.trace.back().s;
  EXPECT_TRUE(s.torque_enabled);
  EXPECT_EQ(s.faults, 0u);
  for (int i = 0; i < kExos; ++i) {
    EXPECT_TRUE(all_zero(s.exo[i].coupling_k)) << i;
    EXPECT_TRUE(all_zero(s.exo[i].tau_int_desired)) << i;
  }
  // Set again: ramps in from zero at 50 Nm/rad per s.
  ASSERT_TRUE(e.set_coupling(joint_coupling(30, 4)));
  const int from = static_cast<int>(f.trace.size());
  f.tick(10);
  for (int k = from; k < from + 10; ++k) {
    const double K = f.trace[k].s.exo[0].coupling_k[0];
    EXPECT_LE(K, 50 * f.period() * (k - from + 1) + 1e-9) << k;
    EXPECT_GE(K, f.trace[k - 1].s.exo[0].coupling_k[0]) << k;
  }
  EXPECT_GT(f.trace.back().s.exo[0].coupling_k[0], 0.0);
  f.finish();
  EXPECT_NE(f.find_event(log::EventKind::Info, -1,
                         "command clear_faults refused: exo A: dead_man still holds"),
            nullptr);
  EXPECT_NE(f.find_event(log::EventKind::Info, -1, "faults cleared by the operator"), nullptr);
}

// Level 1 through the whole engine: loop overruns (a clock that reports them) drop the
// coupling on both; its torques fade out within drop_ramp_time from their last values; both
// keep transparency.
class OverrunClock final : public EngineClock {
 public:
  explicit OverrunClock(Nanos period) : EngineClock(period) {}
  Time now() const override { return t_; }
  Time next_cycle() override {
    ++stats_.ticks;
    if (pending_ > 0) {
      --pending_;
      ++stats_.overruns;
    }
    return t_ += period_;
  }
  bool stepped() const override { return true; }
  can::Clock::time_point pdo_deadline(Time) const override { return can::Clock::time_point::min(); }
  void overrun_next(int ticks) { pending_ += ticks; }

 private:
  Time t_{};
  int pending_ = 0;
};

TEST(Faults, LoopOverrunsDropTheCouplingAndItFadesOut) {
  const DyadConfig config = sim_config();
  LoggedSession session;
  EngineOptions o;
  auto clock = std::make_unique<OverrunClock>(Nanos(config.period_ns()));
  OverrunClock& c = *clock;
  o.custom_clock = std::move(clock);
  o.writer = session.writer.get();
  std::ostringstream out;
  o.out = &out;
  auto engine = Engine::create(config, backends::make_simulated_backend(config), std::move(o));
  ASSERT_TRUE(engine->start_up().ok) << out.str();
  ASSERT_TRUE(engine->enable_torque());
  engine->run_ticks(20);
  session.begin_trial(1, "overruns");
  ASSERT_TRUE(engine->begin_trial(1, "overruns", joint_coupling(70, 10)));
  engine->run_until(engine->now() + 2.5);
  const SupervisorConfig& sc = config.supervisor;

  // max_overruns (3) in a row: allowed.
  c.overrun_next(static_cast<int>(sc.max_overruns));
  engine->run_ticks(10);
  ASSERT_EQ(engine->snapshot().faults, 0u);
  engine->run_until(engine->now() + sc.overrun_window + 0.1);  // the window slides past them
  // One more than allowed within the window: the fault on the tick of the last one.
  c.overrun_next(static_cast<int>(sc.max_overruns) + 1);
  std::vector<Snapshot> trace{engine->snapshot()};
  for (int k = 0; k < 60; ++k) {
    engine->run_ticks(1);
    trace.push_back(engine->snapshot());
  }
  int k = -1;
  for (std::size_t n = 0; n < trace.size() && k < 0; ++n)
    if (trace[n].faults != 0) k = static_cast<int>(n);
  ASSERT_EQ(k, static_cast<int>(sc.max_overruns) + 1);
  const Snapshot& s = trace[k];
  EXPECT_EQ(s.level, Reaction::kDropCoupling);
  EXPECT_EQ(s.faults, bit(FaultKind::kOverrun));
  EXPECT_FALSE(s.coupling_active);
  const double dt = config.period();
  const int fade_ticks = static_cast<int>(std::ceil(sc.drop_ramp_time / dt - 1e-9));
  const Snapshot& before = trace[k - 1];
  ASSERT_FALSE(all_zero(before.exo[1].tau_int_desired));
  for (int n = 0; n < fade_ticks + 5; ++n) {
    const Snapshot& t = trace[k + n];
    const double factor = std::max(0.0, 1.0 - (n + 1) * dt / sc.drop_ramp_time);
    for (int i = 0; i < kExos; ++i) {
      EXPECT_EQ(t.exo[i].torque, TorqueState::kEnabled) << "transparency";
      EXPECT_FALSE(t.exo[i].stopped);
      EXPECT_TRUE(all_zero(t.exo[i].coupling_k)) << "decoupled from the fault tick";
      for (int j = 0; j < 5; ++j)
        EXPECT_NEAR(t.exo[i].tau_int_desired[j], before.exo[i].tau_int_desired[j] * factor, 1e-9)
            << "tick " << n << " exo " << i << " coordinate " << j;
    }
  }
  EXPECT_TRUE(all_zero(trace[k + fade_ticks - 1].exo[0].tau_int_desired));
  report("loop overruns: level 1 on the tick of overrun",
         std::to_string(sc.max_overruns + 1) + ", coupling faded out in " + ticks(fade_ticks, dt));
  ASSERT_TRUE(engine->end_trial());
  ASSERT_TRUE(engine->wait_idle(2));
  engine->run_ticks(5);
  ASSERT_TRUE(session.writer->close());
  const auto events = read_events(session.dir());
  bool fault = false, reaction = false;
  for (const log::Event& e : events) {
    fault = fault || (e.kind == log::EventKind::Fault && e.tick == s.tick &&
                      std::string(e.text).rfind("overrun: 4 loop overruns", 0) == 0);
    reaction = reaction || (e.kind == log::EventKind::SafetyReaction && e.tick == s.tick &&
                            std::string(e.text).find("level 1 (drop coupling)") == 0);
  }
  EXPECT_TRUE(fault);
  EXPECT_TRUE(reaction);
}

}  // namespace
}  // namespace exodyad::engine::testing
