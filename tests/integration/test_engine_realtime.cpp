// The real-time mode: the same engine on the RealClock with its own loop thread (the simulated
// dyad in lockstep, paced by the wall clock). No timing is asserted: only that start-up runs on
// the loop thread, the loop keeps ticking while other threads read the snapshot and queue
// commands, what was granted is reported, and stop() ramps down, stops both exos and joins.
#include <gmock/gmock.h>

#include <atomic>
#include <thread>

#include "engine_session.hpp"

namespace exodyad::engine::testing {
namespace {

using ::testing::HasSubstr;

TEST(EngineRealTime, StartsTicksAndStopsSafely) {
  DyadConfig c = sim_config();
  for (ExoConfig& e : c.exo) e.hw.strain_zeroing_time = 0.05;  // keep the wall time short
  c.realtime.priority = 0;         // a test on a shared machine asks for no SCHED_FIFO
  c.supervisor.max_overruns = 31;  // nor fails on the overruns a loaded machine causes
  c.supervisor.overrun_window = 0.1;
  c.realtime.lock_memory = false;
  std::ostringstream out;
  EngineOptions o;
  o.clock = ClockKind::kRealTime;
  o.out = &out;
  auto engine = Engine::create(c, backends::make_simulated_backend(c), std::move(o));
  Engine& e = *engine;
  EXPECT_FALSE(e.stepped());
  const StartupResult r = e.start_up();
  ASSERT_TRUE(r.ok) << r.message << out.str();
  EXPECT_TRUE(e.running());
  EXPECT_THAT(out.str(), HasSubstr("real-time: SCHED_OTHER (SCHED_FIFO not requested"));
  EXPECT_THROW(e.run_ticks(1), std::logic_error);  // the loop thread owns the ticks

  ASSERT_TRUE(e.enable_torque());
  ASSERT_TRUE(e.set_coupling(joint_coupling(30, 4)));
  const double t0 = e.now();
  e.wait_until(t0 + 0.3);
  EXPECT_GE(e.now(), t0 + 0.3);
  EXPECT_TRUE(e.wait_idle(1));
  const Snapshot s = e.snapshot();
  EXPECT_TRUE(s.torque_enabled);
  EXPECT_TRUE(s.coupling_active);
  EXPECT_GT(s.exo[0].coupling_k[0], 0.0);
  EXPECT_EQ(s.faults, 0u);

  e.stop();
  EXPECT_FALSE(e.running());
  const Snapshot end = e.snapshot();
  EXPECT_EQ(end.exo[0].torque, TorqueState::kStopped);
  EXPECT_EQ(end.exo[1].torque, TorqueState::kStopped);
  for (int i = 0; i < kExos; ++i)
    for (int j = 0; j < 4; ++j)
      EXPECT_EQ(EngineTester::device(e, i).drive(j).state(), canopen::Cia402State::SwitchedOn);
  e.stop();  // idempotent
}

// A change queued just before stop() is applied, not refused by the orderly end's abort, however
// the loop thread's ticks fall: here the loop is held inside a tick, past the tick's commands,
// until stop() was called (the REPL's last "off" before the end of its input, logged as the
// operator's change and not as refused).
TEST(EngineRealTime, WhatWasQueuedBeforeStopIsApplied) {
  struct HoldOneTick final : TickProbe {
    const Engine* engine = nullptr;
    std::atomic<bool> armed{false}, holding{false};
    void after_read(int exo, devices::X2Reading& /*reading*/) override {
      if (exo != 0 || !armed.exchange(false)) return;
      holding.store(true);
      while (!engine->stop_requested()) std::this_thread::yield();
    }
  } hold;
  DyadConfig c = sim_config();
  for (ExoConfig& e : c.exo) e.hw.strain_zeroing_time = 0.05;
  c.realtime.priority = 0;
  c.realtime.lock_memory = false;
  // The held tick overruns, and so may a slow (sanitized, loaded) build: no overrun fault may
  // refuse the change for its own reason.
  c.supervisor.max_overruns = 31;
  c.supervisor.overrun_window = 1e-6;
  std::ostringstream out;
  EngineOptions o;
  o.clock = ClockKind::kRealTime;
  o.out = &out;
  o.probe = &hold;
  auto engine = Engine::create(c, backends::make_simulated_backend(c), std::move(o));
  Engine& e = *engine;
  hold.engine = engine.get();
  ASSERT_TRUE(e.start_up().ok) << out.str();
  ASSERT_TRUE(e.enable_torque());
  ASSERT_TRUE(e.wait_idle(1));
  const Snapshot before = e.snapshot();

  hold.armed.store(true);
  while (!hold.holding.load()) std::this_thread::yield();
  ASSERT_TRUE(e.set_coupling(joint_coupling(30, 4)));
  e.stop();
  const Snapshot after = e.snapshot();
  EXPECT_EQ(after.commands_applied, before.commands_applied + 1);
  EXPECT_EQ(after.commands_rejected, before.commands_rejected);
}

}  // namespace
}  // namespace exodyad::engine::testing
