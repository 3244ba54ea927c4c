// The clocks: stepped (exact periods), real (absolute boundaries; late ticks run at once, whole
// missed periods are skipped and counted, never run back to back), with a scripted time source.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "engine/clock.hpp"

namespace exodyad::engine {
namespace {

using std::chrono::microseconds;
using std::chrono::milliseconds;

Time at(microseconds us) { return Time{} + us; }

TEST(SteppedClock, AdvancesByExactlyOnePeriod) {
  SteppedClock c(Nanos(3'003'003));
  EXPECT_EQ(c.now(), Time{});
  for (int k = 1; k <= 1000; ++k) EXPECT_EQ(c.next_cycle(), Time{} + k * Nanos(3'003'003));
  EXPECT_EQ(c.stats().ticks, 1000u);
  EXPECT_EQ(c.stats().late, 0u);
  EXPECT_EQ(c.pdo_deadline(c.now()), can::Clock::time_point::min());
  EXPECT_TRUE(c.stepped());
}

// Time moves only when the clock sleeps or the test says work took time.
class ScriptedTime final : public MonotonicSource {
 public:
  explicit ScriptedTime(Time& t, std::vector<Time>& sleeps) : t_(t), sleeps_(sleeps) {}
  Time now() const override { return t_; }
  void sleep_until(Time t) override {
    sleeps_.push_back(t);
    if (t > t_) t_ = t;
  }

 private:
  Time& t_;
  std::vector<Time>& sleeps_;
};

struct Fixture {
  Time t{};
  std::vector<Time> sleeps;
  RealClock clock{milliseconds(3), microseconds(2250), std::make_unique<ScriptedTime>(t, sleeps)};
};

TEST(RealClock, SleepsToAbsoluteBoundaries) {
  Fixture f;
  // Work of 1 ms per tick: every tick sleeps to the next 3 ms boundary, no drift.
  for (int k = 1; k <= 5; ++k) {
    EXPECT_EQ(f.clock.next_cycle(), at(microseconds(3000 * k)));
    f.t += microseconds(1000);
  }
  EXPECT_EQ(f.sleeps.size(), 5u);
  EXPECT_EQ(f.clock.stats().late, 0u);
  EXPECT_EQ(f.clock.stats().overruns, 0u);
  EXPECT_EQ(f.clock.pdo_deadline(at(microseconds(3000))), at(microseconds(5250)));
}

TEST(RealClock, ALateTickRunsAtOnceWithoutShiftingTheSchedule) {
  Fixture f;
  EXPECT_EQ(f.clock.next_cycle(), at(milliseconds(3)));
  f.t += microseconds(4500);                             // work overran the 6 ms boundary by 1.5 ms
  EXPECT_EQ(f.clock.next_cycle(), at(milliseconds(6)));  // runs now, late
  EXPECT_EQ(f.sleeps.size(), 1u);
  f.t += microseconds(100);
  EXPECT_EQ(f.clock.next_cycle(), at(milliseconds(9)));  // back on the grid, slept
  EXPECT_EQ(f.sleeps.size(), 2u);
  EXPECT_EQ(f.clock.stats().late, 1u);
  EXPECT_EQ(f.clock.stats().overruns, 0u);
  EXPECT_EQ(f.clock.stats().skipped, 0u);
  EXPECT_EQ(f.clock.stats().max_lateness, microseconds(1500));
}

TEST(RealClock, AStallSkipsTheMissedPeriodsInsteadOfBursting) {
  Fixture f;
  EXPECT_EQ(f.clock.next_cycle(), at(milliseconds(3)));
  f.t += microseconds(1000);
  EXPECT_EQ(f.clock.next_cycle(), at(milliseconds(6)));
  f.t = at(milliseconds(16));  // a 10 ms stall: the boundaries at 9 and 12 ms have passed
  // One tick at the latest passed boundary (15 ms), late by 1 ms; 9 and 12 are skipped.
  EXPECT_EQ(f.clock.next_cycle(), at(milliseconds(15)));
  EXPECT_EQ(f.clock.stats().skipped, 2u);
  EXPECT_EQ(f.clock.stats().overruns, 1u);
  EXPECT_EQ(f.clock.stats().late, 1u);
  EXPECT_EQ(f.clock.stats().max_lateness, milliseconds(1));
  // The next tick waits for its boundary: no second tick without sleeping (no burst).
  const std::size_t slept = f.sleeps.size();
  f.t += microseconds(500);
  EXPECT_EQ(f.clock.next_cycle(), at(milliseconds(18)));
  EXPECT_EQ(f.sleeps.size(), slept + 1);
  EXPECT_EQ(f.sleeps.back(), at(milliseconds(18)));
  EXPECT_EQ(f.clock.stats().ticks, 4u);
}

TEST(RealClock, StallOfExactlyOnePeriodSkipsOne) {
  Fixture f;
  EXPECT_EQ(f.clock.next_cycle(), at(milliseconds(3)));
  f.t = at(milliseconds(9));  // the 6 ms boundary passed a whole period ago
  EXPECT_EQ(f.clock.next_cycle(), at(milliseconds(9)));
  EXPECT_EQ(f.clock.stats().skipped, 1u);
  EXPECT_EQ(f.clock.stats().max_lateness, Nanos(0));
}

// The scheduler's delay: the clock wakes after its boundary. That delay is the tick's lateness,
// not only the start of a tick that needed no sleep.
class LateWaking final : public MonotonicSource {
 public:
  LateWaking(Time& t, Nanos& delay) : t_(t), delay_(delay) {}
  Time now() const override { return t_; }
  void sleep_until(Time t) override { t_ = std::max(t_, t + delay_); }

 private:
  Time& t_;
  Nanos& delay_;
};

TEST(RealClock, TheLatenessOfATickIsItsWakeUpsDelayAfterTheBoundary) {
  Time t{};
  Nanos delay = microseconds(40);
  RealClock clock{milliseconds(3), microseconds(2250), std::make_unique<LateWaking>(t, delay)};
  EXPECT_EQ(clock.next_cycle(), at(milliseconds(3)));
  EXPECT_EQ(clock.stats().lateness, microseconds(40));
  delay = microseconds(700);
  t += microseconds(100);
  EXPECT_EQ(clock.next_cycle(), at(milliseconds(6)));
  EXPECT_EQ(clock.stats().lateness, microseconds(700));
  delay = Nanos(0);
  t += microseconds(100);
  EXPECT_EQ(clock.next_cycle(), at(milliseconds(9)));
  EXPECT_EQ(clock.stats().lateness, Nanos(0));
  EXPECT_EQ(clock.stats().max_lateness, microseconds(700));
  EXPECT_EQ(clock.stats().late, 0u) << "every tick slept: none began late by itself";
  t += microseconds(3500);  // work overran the 12 ms boundary by 0.5 ms: no sleep
  EXPECT_EQ(clock.next_cycle(), at(milliseconds(12)));
  EXPECT_EQ(clock.stats().lateness, microseconds(500));
}

}  // namespace
}  // namespace exodyad::engine
