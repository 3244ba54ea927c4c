#include "log/loop_timing.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace exodyad::log {
namespace {

using H = TimingHistogram;

// The lower edges, computed once at load time so that the loop's first tick finds them ready.
const std::array<double, H::kBins> kLowerEdges = [] {
  std::array<double, H::kBins> e{};
  for (int b = 1; b < H::kBins; ++b)
    e[b] = H::kFirstEdgeUs * std::pow(10.0, static_cast<double>(b - 1) / H::kPerDecade);
  return e;
}();

}  // namespace

std::string duration_text(double us) {
  char b[32];
  if (us < 1000)
    std::snprintf(b, sizeof b, "%.3g us", us);
  else
    std::snprintf(b, sizeof b, "%.3g ms", us / 1000);
  return b;
}

double TimingHistogram::lower_edge_us(int b) { return kLowerEdges[static_cast<std::size_t>(b)]; }

double TimingHistogram::upper_edge_us(int b) {
  return b + 1 < kBins ? lower_edge_us(b + 1) : std::numeric_limits<double>::infinity();
}

void TimingHistogram::add(double us) noexcept {
  if (!(us > 0)) us = 0;  // NaN too: a clock that went backwards is no lateness
  int b;
  if (us < kFirstEdgeUs) {
    b = 0;
  } else if (us >= kLowerEdges[kBins - 1]) {
    b = kBins - 1;
  } else {
    // The logarithm finds the bin; the edges themselves decide at a boundary (rounding).
    b = 1 + static_cast<int>(std::floor(std::log10(us / kFirstEdgeUs) * kPerDecade));
    if (b < 1) b = 1;
    if (b > kBins - 2) b = kBins - 2;
    while (b > 1 && us < kLowerEdges[static_cast<std::size_t>(b)]) --b;
    while (b < kBins - 2 && us >= kLowerEdges[static_cast<std::size_t>(b + 1)]) ++b;
  }
  ++counts_[static_cast<std::size_t>(b)];
  ++count_;
  if (us > max_us_) max_us_ = us;
}

double TimingHistogram::quantile_us(double q) const {
  if (count_ == 0) return 0;
  const auto rank = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_))));
  std::uint64_t seen = 0;
  for (int b = 0; b < kBins; ++b) {
    seen += counts_[static_cast<std::size_t>(b)];
    if (seen >= rank) return std::min(upper_edge_us(b), max_us_);
  }
  return max_us_;
}

TimingDistribution TimingDistribution::of(const TimingHistogram& h) {
  TimingDistribution d;
  d.count = h.count();
  d.p50_us = h.quantile_us(0.5);
  d.p99_us = h.quantile_us(0.99);
  d.p999_us = h.quantile_us(0.999);
  d.max_us = h.max_us();
  d.counts = h.counts();
  return d;
}

std::string timing_summary(const LoopTiming& t) {
  std::string s = "loop timing: ";
  s += t.stepped ? "stepped clock" : "real time";
  s += ", " + std::to_string(t.ticks) + " ticks of " + duration_text(t.period_us) + "; ";
  if (t.lateness) {
    const TimingDistribution& l = *t.lateness;
    s += "start lateness p50 " + duration_text(l.p50_us) + ", p99 " + duration_text(l.p99_us) +
         ", p99.9 " + duration_text(l.p999_us) + ", max " + duration_text(l.max_us) + "; ";
  } else {
    s += "no start lateness (simulated time); ";
  }
  const TimingDistribution& c = t.compute;
  s += "tick time p50 " + duration_text(c.p50_us) + ", p99 " + duration_text(c.p99_us) + ", max " +
       duration_text(c.max_us) + "; " + std::to_string(t.overruns) + " overruns, " +
       std::to_string(t.skipped_periods) + " skipped periods";
  if (!t.stepped) {
    s += t.sched_fifo ? "; SCHED_FIFO " + std::to_string(t.sched_priority) : "; SCHED_OTHER";
    s += t.memory_locked ? ", memory locked" : ", memory not locked";
  }
  return s;
}

}  // namespace exodyad::log
