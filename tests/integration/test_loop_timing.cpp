// The loop's timing record of the engine: on the stepped clock the tick times and the clock's
// overruns without any lateness; in real time the lateness too, with the overruns and skipped
// periods of a tick the fault-injection probe holds past several periods. Only consistency and
// counts that the stall causes are checked, no timing.
#include <gtest/gtest.h>

#include <numeric>
#include <thread>

#include "engine_session.hpp"

namespace exodyad::engine::testing {
namespace {

void expect_consistent(const log::TimingDistribution& d, std::uint64_t ticks, const char* what) {
  EXPECT_EQ(d.count, ticks) << what;
  EXPECT_EQ(std::accumulate(d.counts.begin(), d.counts.end(), std::uint64_t{0}), ticks) << what;
  EXPECT_GT(d.p50_us, 0.0) << what;
  EXPECT_LE(d.p50_us, d.p99_us) << what;
  EXPECT_LE(d.p99_us, d.p999_us) << what;
  EXPECT_LE(d.p999_us, d.max_us) << what;
}

// Stepped, with an overrun (and its skipped periods) on demand: what a stall would count.
class StallingSteppedClock final : public EngineClock {
 public:
  explicit StallingSteppedClock(Nanos period) : EngineClock(period) {}
  Time now() const override { return t_; }
  Time next_cycle() override {
    ++stats_.ticks;
    if (stall_ > 0) {
      t_ += stall_ * period_;
      stats_.skipped += static_cast<std::uint64_t>(stall_);
      ++stats_.overruns;
      stall_ = 0;
    }
    return t_ += period_;
  }
  bool stepped() const override { return true; }
  can::Clock::time_point pdo_deadline(Time) const override { return can::Clock::time_point::min(); }
  void stall(int periods) { stall_ = periods; }

 private:
  Time t_{};
  int stall_ = 0;
};

TEST(LoopTiming, TheSteppedClockRecordsTickTimesAndOverrunsButNoLateness) {
  const DyadConfig config = sim_config();
  EngineOptions o;
  auto clock = std::make_unique<StallingSteppedClock>(Nanos(config.period_ns()));
  StallingSteppedClock& c = *clock;
  o.custom_clock = std::move(clock);
  std::ostringstream out;
  o.out = &out;
  auto engine = Engine::create(config, backends::make_simulated_backend(config), std::move(o));
  ASSERT_TRUE(engine->start_up().ok) << out.str();
  ASSERT_TRUE(engine->enable_torque());
  engine->run_ticks(100);
  c.stall(4);
  engine->run_ticks(50);
  c.stall(2);
  engine->run_ticks(50);

  const log::LoopTiming t = engine->loop_timing();
  EXPECT_TRUE(t.stepped);
  EXPECT_FALSE(t.lateness) << "no lateness on simulated time";
  EXPECT_EQ(t.ticks, static_cast<std::uint64_t>(engine->snapshot().tick + 1));
  EXPECT_EQ(t.ticks, 200u);
  expect_consistent(t.compute, t.ticks, "tick time");
  EXPECT_EQ(t.overruns, 2u);
  EXPECT_EQ(t.skipped_periods, 6u);
  EXPECT_NEAR(t.period_us, 1e6 / config.rate_hz, 1e-3);
  EXPECT_FALSE(t.sched_fifo);
  EXPECT_FALSE(t.memory_locked);
  EXPECT_EQ(t.real_time, "real-time: not asked (stepped clock)");
}

// Holds one tick of the loop thread past several periods (busy: no sleep in the tick).
struct Stall final : TickProbe {
  Nanos hold{0};
  std::atomic<bool> armed{false}, done{false};
  void after_read(int exo, devices::X2Reading& /*reading*/) override {
    if (exo != 0 || !armed.exchange(false)) return;
    const auto until = can::Clock::now() + hold;
    while (can::Clock::now() < until) {
    }
    done.store(true);
  }
};

TEST(LoopTiming, RealTimeRecordsLatenessAndTheOverrunOfAStalledTick) {
  DyadConfig c = sim_config();
  for (ExoConfig& e : c.exo) e.hw.strain_zeroing_time = 0.05;
  c.realtime.priority = 0;  // a test on a shared machine asks for no SCHED_FIFO
  c.realtime.lock_memory = false;
  c.supervisor.max_overruns = 31;  // the stall is no fault here, nor a loaded machine's
  c.supervisor.overrun_window = 0.1;
  Stall stall;
  stall.hold = 4 * Nanos(c.period_ns());  // the next three boundaries pass during the tick
  std::ostringstream out;
  EngineOptions o;
  o.clock = ClockKind::kRealTime;
  o.out = &out;
  o.probe = &stall;
  auto engine = Engine::create(c, backends::make_simulated_backend(c), std::move(o));
  Engine& e = *engine;
  ASSERT_TRUE(e.start_up().ok) << out.str();
  EXPECT_THROW((void)e.loop_timing(), std::logic_error) << "not while the loop runs";
  ASSERT_TRUE(e.enable_torque());
  e.wait_until(e.now() + 0.1);
  stall.armed.store(true);
  while (!stall.done.load()) std::this_thread::yield();
  e.wait_until(e.now() + 0.05);
  e.stop();

  const log::LoopTiming t = e.loop_timing();
  EXPECT_FALSE(t.stepped);
  EXPECT_EQ(t.ticks, static_cast<std::uint64_t>(e.snapshot().tick + 1));
  ASSERT_TRUE(t.lateness);
  expect_consistent(*t.lateness, t.ticks, "lateness");
  expect_consistent(t.compute, t.ticks, "tick time");
  EXPECT_GE(t.overruns, 1u);
  EXPECT_GE(t.skipped_periods, 3u);
  EXPECT_GE(t.compute.max_us, 4 * c.period() * 1e6) << "the stalled tick is the longest";
  EXPECT_FALSE(t.sched_fifo);
  EXPECT_EQ(t.sched_priority, 0);
  EXPECT_FALSE(t.memory_locked);
  EXPECT_EQ(t.real_time.rfind("real-time: SCHED_OTHER (SCHED_FIFO not requested", 0), 0u)
      << t.real_time;
}

}  // namespace
}  // namespace exodyad::engine::testing
