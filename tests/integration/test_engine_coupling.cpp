// Transparency, then the paper's hard joint coupling (K = 70 Nm/rad, C = 10 Nm s/rad) rendered
// through the whole engine against the simulated dyad: the users' joint-angle difference shrinks
// (a bidirectional spring pulls the pair together), and the session folder records the trial
// boundaries and the coupling settings.
#include <gmock/gmock.h>

#include <cmath>
#include <cstring>

#include "engine_session.hpp"

namespace exodyad::engine::testing {
namespace {

struct Difference {
  double hip = 0, knee = 0;  // mean |q_A - q_B| over both legs, rad
};

// Runs until `end` (engine time), averaging |q_A - q_B| from `from` on.
Difference run_and_measure(Engine& e, double from, double end) {
  Difference d;
  long n = 0;
  while (e.now() < end) {
    e.run_ticks(1);
    if (e.now() < from) continue;
    const Snapshot s = e.snapshot();
    const auto& a = s.exo[0].q;
    const auto& b = s.exo[1].q;
    d.hip += (std::abs(a[1] - b[1]) + std::abs(a[3] - b[3])) / 2;
    d.knee += (std::abs(a[2] - b[2]) + std::abs(a[4] - b[4])) / 2;
    ++n;
  }
  d.hip /= static_cast<double>(n);
  d.knee /= static_cast<double>(n);
  return d;
}

const log::Event* find(const std::vector<log::Event>& events, log::EventKind kind, int trial,
                       const char* key = nullptr, std::size_t after = 0) {
  for (std::size_t i = after; i < events.size(); ++i) {
    const log::Event& e = events[i];
    if (e.kind == kind && e.trial == trial && (key == nullptr || std::strcmp(e.key, key) == 0))
      return &e;
  }
  return nullptr;
}

TEST(EngineCoupling, HardJointCouplingReducesTheDifferenceAndIsLogged) {
  LoggedSession session;
  Rig rig(sim_config(), session.writer.get());
  rig.start();
  Engine& e = *rig.engine;

  session.begin_trial(1, "transparent");
  ASSERT_TRUE(e.begin_trial(1, "transparent", coupling::CouplingSettings{}));
  const double t1 = e.now();
  const Difference free = run_and_measure(e, t1 + 4, t1 + 20);
  ASSERT_TRUE(e.end_trial());
  ASSERT_TRUE(e.wait_idle(5));

  session.begin_trial(2, "hard");
  ASSERT_TRUE(e.begin_trial(2, "hard", joint_coupling(70, 10)));
  const double t2 = e.now();
  const Difference hard = run_and_measure(e, t2 + 8, t2 + 26);
  EXPECT_EQ(e.snapshot().exo[0].coupling_k[0], 70.0);
  EXPECT_EQ(e.snapshot().faults, 0u);
  ASSERT_TRUE(e.end_trial());
  ASSERT_TRUE(e.wait_idle(10));
  EXPECT_EQ(e.snapshot().trial, 0);
  EXPECT_TRUE(e.snapshot().coupling_idle);
  std::printf("mean |q_A - q_B|: transparent hip %.1f knee %.1f deg; hard hip %.1f knee %.1f deg\n",
              free.hip * 180 / M_PI, free.knee * 180 / M_PI, hard.hip * 180 / M_PI,
              hard.knee * 180 / M_PI);
  // The spring pulls the users together: clearly smaller differences, hip and knee.
  EXPECT_LT(hard.hip, 0.8 * free.hip);
  EXPECT_LT(hard.knee, 0.8 * free.knee);
  ASSERT_TRUE(session.writer->close());

  // events.csv: trial 1 starts and ends, then trial 2 starts, its coupling is set (0 -> 70 and
  // 0 -> 10 Nm s/rad) and, at its end, ramped back to none before it ends.
  const auto events = read_events(session.dir());
  const log::Event* s1 = find(events, log::EventKind::TrialStart, 1);
  const log::Event* e1 = find(events, log::EventKind::TrialEnd, 1);
  const log::Event* s2 = find(events, log::EventKind::TrialStart, 2);
  const log::Event* k_on = find(events, log::EventKind::ParamChange, 2, "coupling.joint.k.hip_l");
  const log::Event* e2 = find(events, log::EventKind::TrialEnd, 2);
  ASSERT_TRUE(s1 && e1 && s2 && k_on && e2);
  EXPECT_STREQ(s1->text, "transparent");
  EXPECT_STREQ(s2->text, "hard");
  EXPECT_LT(s1, e1);
  EXPECT_LT(e1, s2);
  EXPECT_LT(s2, k_on);
  EXPECT_STREQ(k_on->old_value, "0");
  EXPECT_STREQ(k_on->new_value, "70");
  EXPECT_EQ(k_on->source, log::ParamSource::Protocol);
  const log::Event* space = find(events, log::EventKind::ParamChange, 2, "coupling.space");
  ASSERT_TRUE(space);
  EXPECT_STREQ(space->new_value, "joint");
  const log::Event* c_on = find(events, log::EventKind::ParamChange, 2, "coupling.joint.c.knee_r");
  ASSERT_TRUE(c_on);
  EXPECT_STREQ(c_on->new_value, "10");
  const log::Event* k_off = find(events, log::EventKind::ParamChange, 2, "coupling.joint.k.hip_l",
                                 static_cast<std::size_t>(k_on - events.data()) + 1);
  ASSERT_TRUE(k_off);
  EXPECT_STREQ(k_off->new_value, "0");
  EXPECT_LT(k_off, e2);
  // The ramp out takes K / (50 Nm/rad per s) = 1.4 s (coupling::RampRates default).
  EXPECT_NEAR(e2->time - k_off->time, 70.0 / 50.0, 0.05);

  // The trial CSVs: one row per tick and exo, the trial's index, the applied gains.
  const auto rows1 = read_rows(trial_file(session.dir(), 1));
  const auto rows2 = read_rows(trial_file(session.dir(), 2));
  ASSERT_GT(rows1.size(), 2u * 5000);
  ASSERT_GT(rows2.size(), 2u * 8000);
  for (const auto* rows : {&rows1, &rows2})
    for (std::size_t i = 0; i < rows->size(); ++i) {
      const log::TickRow& r = (*rows)[i];
      ASSERT_EQ(r.exo, i % 2);
      ASSERT_EQ(r.tick, (*rows)[i - i % 2].tick);
      if (i >= 2) {
        ASSERT_EQ(r.tick, (*rows)[i - 2].tick + 1);
      }
    }
  double k_max = 0;
  for (const log::TickRow& r : rows1) {
    ASSERT_EQ(r.trial, 1);
    ASSERT_EQ(r.coupling_k[0], 0.0);
    ASSERT_GE(r.time, s1->time);
    ASSERT_LE(r.time, e1->time);
  }
  for (const log::TickRow& r : rows2) {
    ASSERT_EQ(r.trial, 2);
    k_max = std::max(k_max, r.coupling_k[3]);
  }
  EXPECT_EQ(k_max, 70.0);
  EXPECT_EQ(rows2.back().coupling_k[0], 0.0);  // ramped out before the trial ended
  EXPECT_EQ(rows2.front().time, s2->time);
  EXPECT_EQ(rows2.back().time, e2->time);
}

TEST(EngineCoupling, BFollowsAActsOnTheFollowerOnly) {
  Rig rig(sim_config(), nullptr, nullptr, simulator(3));
  rig.start();
  Engine& e = *rig.engine;
  ASSERT_TRUE(e.set_coupling(joint_coupling(100, 10, coupling::Direction::BFollowsA)));
  double pulled = 0;
  for (int k = 0; k < 3000; ++k) {
    e.run_ticks(1);
    const Snapshot s = e.snapshot();
    for (int j = 0; j < 5; ++j) ASSERT_EQ(s.exo[0].tau_int_desired[j], 0.0) << "tick " << k;
    ASSERT_EQ(s.exo[0].coupling_k[1], 0.0);
    pulled = std::max(pulled, std::abs(s.exo[1].tau_int_desired[1]));
  }
  EXPECT_EQ(e.snapshot().exo[1].coupling_k[1], 100.0);
  EXPECT_GT(pulled, 1.0);  // B feels the spring toward A
}

}  // namespace
}  // namespace exodyad::engine::testing
