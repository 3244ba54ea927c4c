// The loop's timing record: the fixed log-spaced bins, quantiles from them (the upper edge of the
// bin, never above the maximum), its session.json keys (lateness absent on the stepped clock)
// and the one-line summary.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "log/loop_timing.hpp"
#include "log/session_info.hpp"

namespace exodyad::log {
namespace {

using H = TimingHistogram;

TEST(TimingHistogram, BinsAreLogSpacedFromOneMicrosecondToOneHundredMilliseconds) {
  EXPECT_EQ(H::kBins, 127);
  EXPECT_EQ(H::lower_edge_us(0), 0.0);
  EXPECT_DOUBLE_EQ(H::lower_edge_us(1), 1.0);
  EXPECT_DOUBLE_EQ(H::lower_edge_us(1 + H::kPerDecade), 10.0);
  EXPECT_DOUBLE_EQ(H::lower_edge_us(H::kBins - 1), 100000.0);
  EXPECT_TRUE(std::isinf(H::upper_edge_us(H::kBins - 1)));
  for (int b = 2; b < H::kBins; ++b)
    EXPECT_NEAR(H::lower_edge_us(b) / H::lower_edge_us(b - 1), std::pow(10.0, 1.0 / 25), 1e-12);
}

TEST(TimingHistogram, AValueLandsInTheBinOfItsEdges) {
  for (int b = 1; b < H::kBins - 1; ++b) {
    H h;
    h.add(H::lower_edge_us(b));                                   // a lower edge is inside
    h.add(std::nextafter(H::upper_edge_us(b), 0.0));              // just below the next edge
    h.add(std::sqrt(H::lower_edge_us(b) * H::upper_edge_us(b)));  // the middle
    EXPECT_EQ(h.counts()[static_cast<std::size_t>(b)], 3u) << "bin " << b;
  }
  H h;
  h.add(0.2);
  h.add(-5);   // a clock that went backwards: no lateness
  h.add(NAN);  // the same
  h.add(250000);
  EXPECT_EQ(h.counts()[0], 3u);
  EXPECT_EQ(h.counts()[H::kBins - 1], 1u);
  EXPECT_EQ(h.max_us(), 250000.0);
}

TEST(TimingHistogram, QuantilesAreUpperBinEdgesCappedAtTheMaximumAndMonotone) {
  H h;
  EXPECT_EQ(h.quantile_us(0.5), 0.0);
  // 1000 ticks: 990 at 40 us, 9 at 900 us, one at 2500 us.
  for (int k = 0; k < 990; ++k) h.add(40);
  for (int k = 0; k < 9; ++k) h.add(900);
  h.add(2500);
  const auto upper_of = [](double us) {
    H one;
    one.add(us);
    for (int b = 0; b < H::kBins; ++b)
      if (one.counts()[static_cast<std::size_t>(b)] == 1) return H::upper_edge_us(b);
    return 0.0;
  };
  EXPECT_DOUBLE_EQ(h.quantile_us(0.5), upper_of(40));
  EXPECT_DOUBLE_EQ(h.quantile_us(0.99), upper_of(40));  // the 990th value
  EXPECT_DOUBLE_EQ(h.quantile_us(0.999), upper_of(900));
  EXPECT_DOUBLE_EQ(h.quantile_us(1.0), 2500.0);  // capped at the exact maximum
  EXPECT_GE(h.quantile_us(0.5), 40.0);
  EXPECT_LE(h.quantile_us(0.5), 40.0 * std::pow(10.0, 1.0 / 25));  // within one bin
  const TimingDistribution d = TimingDistribution::of(h);
  EXPECT_EQ(d.count, 1000u);
  EXPECT_LE(d.p50_us, d.p99_us);
  EXPECT_LE(d.p99_us, d.p999_us);
  EXPECT_LE(d.p999_us, d.max_us);
  EXPECT_EQ(std::accumulate(d.counts.begin(), d.counts.end(), std::uint64_t{0}), d.count);
}

SessionFile minimal_session() {
  SessionFile s;
  s.info.protocol_name = "json_round_trip";
  s.info.rate_hz = 333;
  s.info.software_version = "test";
  return s;
}

LoopTiming real_time_record() {
  H late, tick;
  for (int k = 0; k < 100; ++k) {
    late.add(10 + k);
    tick.add(80 + k / 10.0);
  }
  LoopTiming t;
  t.period_us = 3003.003;
  t.ticks = 100;
  t.overruns = 2;
  t.skipped_periods = 5;
  t.sched_fifo = true;
  t.sched_priority = 80;
  t.memory_locked = true;
  t.real_time = "real-time: SCHED_FIFO 80 granted, memory locked";
  t.lateness = TimingDistribution::of(late);
  t.compute = TimingDistribution::of(tick);
  return t;
}

TEST(LoopTimingJson, RoundTripsUnderItsKeys) {
  SessionFile s = minimal_session();
  s.loop_timing = real_time_record();
  const std::string text = to_json(s);
  for (const char* key : {"\"loop_timing\"", "\"clock\": \"real_time\"", "\"lateness_us\"",
                          "\"compute_us\"", "\"p99_9\"", "\"bin_lower_us\"", "\"overruns\": 2",
                          "\"skipped_periods\": 5", "\"sched_fifo\": true"})
    EXPECT_NE(text.find(key), std::string::npos) << key;
  const SessionFile back = parse_session_json(text, "session.json");
  ASSERT_TRUE(back.loop_timing);
  const LoopTiming& t = *back.loop_timing;
  EXPECT_FALSE(t.stepped);
  EXPECT_EQ(t.ticks, 100u);
  EXPECT_EQ(t.overruns, 2u);
  EXPECT_EQ(t.skipped_periods, 5u);
  EXPECT_TRUE(t.sched_fifo);
  EXPECT_EQ(t.sched_priority, 80);
  EXPECT_TRUE(t.memory_locked);
  ASSERT_TRUE(t.lateness);
  EXPECT_EQ(t.lateness->counts, s.loop_timing->lateness->counts);
  EXPECT_EQ(t.lateness->p999_us, s.loop_timing->lateness->p999_us);
  EXPECT_EQ(t.compute.max_us, s.loop_timing->compute.max_us);
}

TEST(LoopTimingJson, TheSteppedClockHasNoLatenessAndOldFoldersNoRecord) {
  SessionFile s = minimal_session();
  EXPECT_EQ(to_json(s).find("loop_timing"), std::string::npos);
  EXPECT_FALSE(parse_session_json(to_json(s), "session.json").loop_timing);
  LoopTiming t = real_time_record();
  t.stepped = true;
  t.lateness.reset();
  s.loop_timing = t;
  const std::string text = to_json(s);
  EXPECT_NE(text.find("\"clock\": \"stepped\""), std::string::npos);
  EXPECT_EQ(text.find("lateness"), std::string::npos) << "no zeros in place of the lateness";
  const SessionFile back = parse_session_json(text, "session.json");
  ASSERT_TRUE(back.loop_timing);
  EXPECT_TRUE(back.loop_timing->stepped);
  EXPECT_FALSE(back.loop_timing->lateness);
}

TEST(LoopTimingJson, ABrokenRecordNamesTheField) {
  SessionFile s = minimal_session();
  s.loop_timing = real_time_record();
  std::string text = to_json(s);
  const auto at = text.find("\"clock\": \"real_time\"");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 20, "\"clock\": \"sundial\"");
  try {
    parse_session_json(text, "x/session.json");
    ADD_FAILURE() << "accepted";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("x/session.json: loop_timing.clock: 'sundial'"),
              std::string::npos)
        << e.what();
  }
}

TEST(LoopTimingSummary, OneLineWithTheQuantilesAndTheGrant) {
  LoopTiming t = real_time_record();
  const std::string line = timing_summary(t);
  EXPECT_EQ(line.find('\n'), std::string::npos);
  EXPECT_EQ(line.rfind("loop timing: real time, 100 ticks of 3 ms; start lateness p50 ", 0), 0u)
      << line;
  for (const char* part :
       {"p99.9", "tick time p50", "2 overruns, 5 skipped periods", "SCHED_FIFO 80, memory locked"})
    EXPECT_NE(line.find(part), std::string::npos) << part << " in " << line;
  t.stepped = true;
  t.lateness.reset();
  const std::string stepped = timing_summary(t);
  EXPECT_NE(stepped.find("stepped clock"), std::string::npos);
  EXPECT_NE(stepped.find("no start lateness"), std::string::npos);
  EXPECT_EQ(stepped.find("SCHED"), std::string::npos) << stepped;
}

}  // namespace
}  // namespace exodyad::log
