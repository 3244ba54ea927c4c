#pragma once
// The engine's clocks (docs/architecture.md, Clocks). The same engine code runs on both:
//  - SteppedClock: ticks run back to back, time advances by exactly one period per tick;
//    deterministic (the simulator in lockstep answers each SYNC before its send returns).
//  - RealClock: absolute clock_nanosleep on CLOCK_MONOTONIC to the next period boundary, with
//    overrun accounting: a tick that starts late runs at once; after a stall of one or more
//    whole periods the missed periods are skipped (counted), never run back to back in a burst.
//
// An EngineClock is the clock of the devices' start-up (devices::StartupClock) and, through the
// backend's adapter (src/backends), the simulated nodes' time source: one time base for
// everything, without the engine knowing the slave side of CANopen.
#include <chrono>
#include <cstdint>
#include <memory>

#include "can/bus.hpp"
#include "canopen/types.hpp"
#include "devices/x2_device.hpp"

namespace exodyad::engine {

using canopen::Time;
using Nanos = std::chrono::nanoseconds;

struct ClockStats {
  std::uint64_t ticks = 0;     // next_cycle() calls
  std::uint64_t late = 0;      // ticks that started after their boundary (no sleep was needed)
  std::uint64_t overruns = 0;  // ticks after a stall of >= 1 whole period
  std::uint64_t skipped = 0;   // periods skipped in total (never run)
  // The last tick's start after its boundary: how late the clock woke from its sleep, or how
  // late the tick began when no sleep was needed. Zero on the stepped clock.
  Nanos lateness{0};
  Nanos max_lateness{0};  // the largest of them
};

class EngineClock : public devices::StartupClock {
 public:
  explicit EngineClock(Nanos period) : period_(period) {}
  Nanos period() const override { return period_; }
  // now() (both bases): the current time. next_cycle(): waits for (real) or advances to
  // (stepped) the next tick and returns the tick's time (a period boundary).
  Time now() const override = 0;
  Time next_cycle() override = 0;
  virtual bool stepped() const = 0;
  // Until when a tick at `tick_time` waits for its PDOs (can::Clock). Stepped: min() (the
  // lockstep answers are queued when SYNC's send returns: drain without waiting).
  virtual can::Clock::time_point pdo_deadline(Time tick_time) const = 0;
  const ClockStats& stats() const { return stats_; }

 protected:
  Nanos period_;
  ClockStats stats_;
};

class SteppedClock final : public EngineClock {
 public:
  explicit SteppedClock(Nanos period, Time start = Time{}) : EngineClock(period), t_(start) {}
  Time now() const override { return t_; }
  Time next_cycle() override {
    ++stats_.ticks;
    return t_ += period_;
  }
  bool stepped() const override { return true; }
  can::Clock::time_point pdo_deadline(Time) const override { return can::Clock::time_point::min(); }

 private:
  Time t_;
};

// Where RealClock reads the time and how it sleeps: CLOCK_MONOTONIC by default; tests inject a
// scripted source (no real sleeping).
class MonotonicSource {
 public:
  virtual ~MonotonicSource() = default;
  virtual Time now() const = 0;
  virtual void sleep_until(Time t) = 0;  // absolute; may return early (EINTR is retried)
};
std::unique_ptr<MonotonicSource> posix_monotonic();  // clock_gettime / clock_nanosleep ABSTIME

class RealClock final : public EngineClock {
 public:
  // pdo_wait: how long after a tick's boundary its PDOs are waited for.
  RealClock(Nanos period, Nanos pdo_wait, std::unique_ptr<MonotonicSource> source = nullptr);
  Time now() const override { return source_->now(); }
  Time next_cycle() override;
  bool stepped() const override { return false; }
  can::Clock::time_point pdo_deadline(Time tick_time) const override {
    return tick_time + pdo_wait_;
  }
  // The next boundary is one period after now() (after start-up or a pause of the loop).
  void restart() { started_ = false; }

 private:
  Nanos pdo_wait_;
  std::unique_ptr<MonotonicSource> source_;
  Time next_{};
  bool started_ = false;
};

}  // namespace exodyad::engine
