#include "engine/clock.hpp"

#include <cerrno>
#include <ctime>

namespace exodyad::engine {

namespace {

// can::Clock is std::chrono::steady_clock, which is CLOCK_MONOTONIC on Linux (libstdc++), so the
// tick times, the PDO deadlines and the buses' receive deadlines share one time base.
class PosixMonotonic final : public MonotonicSource {
 public:
  Time now() const override { return can::Clock::now(); }
  void sleep_until(Time t) override {
    const auto ns = std::chrono::duration_cast<Nanos>(t.time_since_epoch()).count();
    timespec ts{static_cast<time_t>(ns / 1'000'000'000), static_cast<long>(ns % 1'000'000'000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
  }
};

}  // namespace

std::unique_ptr<MonotonicSource> posix_monotonic() { return std::make_unique<PosixMonotonic>(); }

RealClock::RealClock(Nanos period, Nanos pdo_wait, std::unique_ptr<MonotonicSource> source)
    : EngineClock(period),
      pdo_wait_(pdo_wait),
      source_(source ? std::move(source) : posix_monotonic()) {}

Time RealClock::next_cycle() {
  ++stats_.ticks;
  const Time t = source_->now();
  if (!started_) {
    started_ = true;
    next_ = t + period_;
  } else {
    next_ += period_;
  }
  if (t >= next_ + period_) {
    // A stall of one or more whole periods: run the latest boundary that has passed, once.
    const auto missed = (t - next_) / period_;
    next_ += missed * period_;
    stats_.skipped += static_cast<std::uint64_t>(missed);
    ++stats_.overruns;
  }
  Time started = t;
  if (t < next_) {
    source_->sleep_until(next_);
    // The wake-up's delay is what the scheduler adds (the loop's timing record keeps it).
    started = source_->now();
  } else if (t > next_) {
    ++stats_.late;
  }
  stats_.lateness = started > next_ ? std::chrono::duration_cast<Nanos>(started - next_) : Nanos(0);
  if (stats_.lateness > stats_.max_lateness) stats_.max_lateness = stats_.lateness;
  return next_;
}

}  // namespace exodyad::engine
