#pragma once
// The loop's timing record: how late each tick started after its period boundary and how long
// it took, as two fixed-bin histograms the real-time loop fills (one writer, no allocation, no
// lock) and that are read once the loop has stopped; the session folder keeps the summary
// (session.json's "loop_timing", exodyad-logs(5)) and `exodyad run` prints it in one line.
//
// Bins: one below 1 us, 25 per decade from 1 us to 100 ms (each 10^(1/25) = 1.096 times the one
// before, about 9.6 % wide), one from 100 ms up. A quantile is the upper edge of the bin that
// holds it, never more than the exact maximum: a value read from the record is at most one bin
// (9.6 %) above the true quantile and never below it.
#include <array>
#include <cstdint>
#include <optional>
#include <string>

namespace exodyad::log {

class TimingHistogram {
 public:
  static constexpr int kPerDecade = 25;
  static constexpr int kDecades = 5;                       // 1 us .. 100 ms
  static constexpr int kBins = kPerDecade * kDecades + 2;  // under 1 us, ..., from 100 ms up
  static constexpr double kFirstEdgeUs = 1.0;

  // The lower edge of bin b in us (bin 0: 0; the last bin has no upper edge).
  static double lower_edge_us(int b);
  static double upper_edge_us(int b);  // +infinity for the last bin

  // The loop thread's side: no allocation, no system call.
  void add(double us) noexcept;

  std::uint64_t count() const { return count_; }
  double max_us() const { return max_us_; }
  const std::array<std::uint64_t, kBins>& counts() const { return counts_; }
  // q in (0, 1]: the upper edge of the bin holding the ceil(q * count())-th smallest value,
  // capped at max_us(); 0 without values.
  double quantile_us(double q) const;

 private:
  std::array<std::uint64_t, kBins> counts_{};
  std::uint64_t count_ = 0;
  double max_us_ = 0;
};

// A distribution as session.json keeps it.
struct TimingDistribution {
  std::uint64_t count = 0;
  double p50_us = 0, p99_us = 0, p999_us = 0, max_us = 0;
  std::array<std::uint64_t, TimingHistogram::kBins> counts{};
  static TimingDistribution of(const TimingHistogram& h);
};

struct LoopTiming {
  // "real_time": the loop thread on CLOCK_MONOTONIC; "stepped": simulated time, ticks back to
  // back, where a tick's lateness means nothing (none is recorded).
  bool stepped = false;
  double period_us = 0;
  std::uint64_t ticks = 0;            // the ticks measured (after start-up)
  std::uint64_t overruns = 0;         // ticks after a stall of one or more whole periods
  std::uint64_t skipped_periods = 0;  // periods never run, in total
  bool sched_fifo = false;            // the loop thread ran SCHED_FIFO at sched_priority
  int sched_priority = 0;
  bool memory_locked = false;  // mlockall succeeded
  std::string real_time;       // the start-up line saying what was asked and granted
  std::optional<TimingDistribution> lateness;  // real time only
  TimingDistribution compute;  // from the tick's start to its snapshot, the PDO wait included
};

// A duration for people: "9.12 us", "123 us", "1.32 ms" (three significant digits).
std::string duration_text(double us);

// "loop timing: real time, 19980 ticks; lateness p50 9.1 us, p99 ..., max ...; tick p50 ...;
// 0 overruns, 0 skipped periods; SCHED_FIFO 80, memory locked": what `exodyad run` prints last.
std::string timing_summary(const LoopTiming& timing);

}  // namespace exodyad::log
