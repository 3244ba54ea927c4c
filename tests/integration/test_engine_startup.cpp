// Start-up of the whole engine against the simulated dyad (stepped clock): bus load printed and
// checked against the ceiling, every node configured (a silent one named), strain gauges zeroed,
// then holding at Switched On with zero torque until torque is enabled explicitly.
#include <gmock/gmock.h>

#include <cmath>

#include "engine_session.hpp"

namespace exodyad::engine::testing {
namespace {

using ::testing::HasSubstr;

// The X2's periodic traffic on its main channel by hand (docs/hardware.md, devices/bus_frames.hpp):
// per cycle SYNC (0 bytes), per drive TPDO1 (4 bytes), TPDO2 (8) and RPDO1 (4), 4 strain gauges
// and 2 feet (8 bytes each), the handle (4 bytes); heartbeats (1 byte) of the master and the 11
// nodes every 50 ms. Worst-case stuffed standard frame with n bytes: 47 + 8n + floor((33+8n)/4)
// bits (ISO 11898-1): 55, 95 and 135 bits for 0, 4 and 8 bytes, 65 for 1.
double main_load_percent_by_hand(double rate_hz) {
  const double cycle_bits = 55 + 4 * (95 + 135 + 95) + 4 * 135 + 2 * 135 + 95;  // 2260
  const double heartbeat_bits_per_s = 12 * 20 * 65.0;                           // 15600
  return (cycle_bits * rate_hz + heartbeat_bits_per_s) / 1e6 * 100;
}

TEST(EngineStartup, HoldsAtSwitchedOnWithZeroTorqueUntilEnabled) {
  Rig rig(sim_config());
  rig.start(/*enable=*/false);
  Engine& e = *rig.engine;
  const std::string out = rig.out.str();
  EXPECT_THAT(out, HasSubstr("strain gauges zeroed"));
  EXPECT_THAT(out, HasSubstr("holding in transparency"));
  for (int i = 0; i < kExos; ++i)
    for (int j = 0; j < 4; ++j)
      EXPECT_EQ(EngineTester::device(e, i).drive(j).state(), canopen::Cia402State::SwitchedOn)
          << i << j;

  // A coupling target while torque is off changes nothing: the drives stay at Switched On and
  // the plants receive zero torque, tick after tick.
  ASSERT_TRUE(e.set_coupling(joint_coupling(70, 10)));
  for (int k = 0; k < 1000; ++k) {
    e.run_ticks(1);
    const Snapshot s = e.snapshot();
    for (int i = 0; i < kExos; ++i) {
      ASSERT_EQ(rig.dyad().nodes(i).applied_torque(), model::Vec4::Zero()) << "tick " << k;
      ASSERT_EQ(s.exo[i].torque, TorqueState::kDisabled);
      ASSERT_EQ(s.exo[i].drive_state[0], canopen::Cia402State::SwitchedOn);
      ASSERT_EQ(s.exo[i].coupling_k[0], 0.0);
    }
    ASSERT_FALSE(s.coupling_active);
  }
  // The users walk meanwhile (they stood during zeroing).
  EXPECT_GT(e.snapshot().exo[0].heel_strikes[0] + e.snapshot().exo[0].heel_strikes[1], 0u);

  // Enabling is explicit: then the drives reach Operation Enabled and WECC's torque arrives.
  ASSERT_TRUE(e.enable_torque());
  e.run_ticks(10);
  for (int i = 0; i < kExos; ++i) {
    for (int j = 0; j < 4; ++j)
      EXPECT_EQ(EngineTester::device(e, i).drive(j).state(),
                canopen::Cia402State::OperationEnabled);
    EXPECT_EQ(e.snapshot().exo[i].torque, TorqueState::kEnabled);
    EXPECT_GT(rig.dyad().nodes(i).applied_torque().cwiseAbs().maxCoeff(), 0.1);
  }
  EXPECT_TRUE(e.snapshot().coupling_active);
}

TEST(EngineStartup, PrintsTheBusLoadAndRefusesALayoutAboveTheCeiling) {
  const double expected = main_load_percent_by_hand(333);  // 76.82 %
  char printed[32];
  std::snprintf(printed, sizeof printed, "%.1f %%", expected);
  {
    DyadConfig c = sim_config();
    c.bus_load_ceiling = std::floor(expected * 10) / 10 + 0.1;  // just above: accepted
    Rig rig(c);
    const StartupResult r = rig.engine->start_up();
    EXPECT_TRUE(r.ok) << r.message;
    EXPECT_THAT(rig.out.str(), HasSubstr(std::string("exo A main (drives, sensors) 'simulated': ") +
                                         printed + " of 1000 kbit/s"));
  }
  DyadConfig c = sim_config();
  c.bus_load_ceiling = std::floor(expected * 10) / 10 - 0.1;  // just below: refused
  Rig rig(c);
  const StartupResult r = rig.engine->start_up();
  EXPECT_FALSE(r.ok);
  EXPECT_THAT(r.message, HasSubstr(std::string("exo A main (drives, sensors) channel "
                                               "'simulated' would carry ") +
                                   printed + " at 333"));
  EXPECT_THAT(r.message, HasSubstr("above the ceiling"));
  // Refused before any bus came up: nothing was configured.
  EXPECT_EQ(rig.backend->dyad(), nullptr);
  EXPECT_FALSE(rig.engine->started_up());
  EXPECT_THROW(rig.engine->run_ticks(1), std::logic_error);
}

TEST(EngineStartup, ANodeThatDoesNotAnswerIsNamed) {
  struct Silence final : TickProbe {
    void after_buses_up(Engine& /*engine*/) override {
      backend->dyad()->nodes(1).silence_node(19, true);  // B's right hip strain gauge
    }
    backends::SimulatedBackend* backend = nullptr;
  } probe;
  DyadConfig c = sim_config();
  c.exo[1].hw.startup.boot_timeout_ms = 50;
  Rig rig(c, nullptr, &probe);
  probe.backend = rig.backend;
  const StartupResult r = rig.engine->start_up();
  EXPECT_FALSE(r.ok);
  EXPECT_THAT(r.message, HasSubstr("X2 'B'"));
  EXPECT_THAT(r.message, HasSubstr("node 19 (strain gauge, right hip)"));
  EXPECT_FALSE(rig.engine->started_up());
}

TEST(EngineStartup, ProtocolLimitsOnlyTightenAndBindWecc) {
  Rig rig(sim_config());
  rig.start();
  Engine& e = *rig.engine;
  control::JointLimits looser = e.config().exo[0].wecc.limits;
  looser.velocity_max[2] += 1;
  const CommandResult r = e.tighten_limits(looser, e.config().coupling_limits);
  EXPECT_EQ(r.status, CommandStatus::kRejected);
  EXPECT_THAT(r.reason, HasSubstr("exo A: joint limits: velocity_max[2]"));
  coupling::CouplingLimits c = e.config().coupling_limits;
  c.joint_k_max = 150;
  EXPECT_THAT(e.tighten_limits(e.config().exo[0].wecc.limits, c).reason,
              HasSubstr("coupling limits: joint_k_max: 150"));

  control::JointLimits tight = e.config().exo[0].wecc.limits;
  tight.torque_max.setConstant(20);
  c.joint_k_max = 50;
  ASSERT_TRUE(e.tighten_limits(tight, c));
  EXPECT_EQ(e.set_coupling(joint_coupling(70, 10)).status, CommandStatus::kRejected);  // > 50
  ASSERT_TRUE(e.set_coupling(joint_coupling(50, 10)));
  double worst = 0;
  for (int k = 0; k < 1000; ++k) {
    e.run_ticks(1);
    for (int i = 0; i < kExos; ++i)
      for (double m : e.snapshot().exo[i].motor_torque) worst = std::max(worst, std::abs(m));
  }
  EXPECT_LE(worst, 20.0 + 1e-9);
  EXPECT_GT(worst, 15.0);  // the bound is what binds (untightened WECC asks for more)
  EXPECT_EQ(e.snapshot().exo[0].coupling_k[0], 50.0);
  // Not in a trial or while coupled.
  EXPECT_EQ(e.tighten_limits(tight, c).status, CommandStatus::kRejected);
}

}  // namespace
}  // namespace exodyad::engine::testing
