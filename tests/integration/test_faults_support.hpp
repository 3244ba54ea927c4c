#pragma once
// Fault injection against the whole engine (simulated dyad, stepped clock, a session folder):
// a coupled trial, a trace of every tick (snapshot and the torque the simulated drives applied),
// and the checks the supervisor owes every fault: the reaction level, the time to reach it (the
// partner decoupled in the same tick, the faulty exo safe within 3 ticks), no torque above the
// limits at any time, and a complete, valid log with the fault in events.csv.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "engine_session.hpp"

namespace exodyad::engine::testing {

// What one tick left behind.
struct TickRecord {
  Snapshot s;
  std::array<model::Vec4, kExos> applied;  // Nm, what each simulated exo's drives applied
  // Each simulated drive's own CiA 402 state (the slave side), [exo][joint].
  std::array<std::array<canopen::Cia402State, 4>, kExos> drives;
  // The drives' velocity actual of this tick as the engine read it, rad/s, [exo][joint].
  std::array<std::array<double, 4>, kExos> drive_qd;
};

inline bool all_zero(const std::array<double, 5>& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return x == 0.0; });
}
inline bool all_zero(const std::array<double, 4>& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return x == 0.0; });
}
inline std::uint32_t bit(FaultKind k) { return 1u << static_cast<int>(k); }

class FaultSession {
 public:
  explicit FaultSession(const DyadConfig& config = sim_config(), TickProbe* probe = nullptr)
      : config_(config), rig_(config, session_.writer.get(), probe) {}

  Engine& engine() { return *rig_.engine; }
  sim::SimDyad& dyad() { return rig_.dyad(); }
  const DyadConfig& config() const { return config_; }
  double period() const { return config_.period(); }

  // Start-up, torque on, trial 1 with the hard coupling (K 70 Nm/rad, C 10 Nm s/rad), fully
  // ramped in (70 / 50 Nm/rad per s = 1.4 s) and walked with for a while.
  void start_coupled_trial(const char* name = "faults") {
    rig_.start();
    session_.begin_trial(1, name);
    ASSERT_TRUE(engine().begin_trial(1, name, joint_coupling(70, 10)));
    run(2.5);
    ASSERT_EQ(engine().snapshot().exo[0].coupling_k[0], 70.0);
    ASSERT_EQ(engine().snapshot().faults, 0u);
  }

  // A further trial (registered with the log first, as the script layer does).
  void begin_trial(int index, const char* name, const coupling::CouplingSettings& c) {
    session_.begin_trial(index, name);
    ASSERT_TRUE(engine().begin_trial(index, name, c));
  }

  void tick(int n = 1) {
    for (int k = 0; k < n; ++k) {
      if (poll_nodes_) dyad().poll();
      engine().run_ticks(1);
      TickRecord r;
      r.s = engine().snapshot();
      for (int i = 0; i < kExos; ++i) {
        r.applied[i] = dyad().nodes(i).applied_torque();
        for (int j = 0; j < 4; ++j) r.drives[i][j] = dyad().nodes(i).drive(j).cia402()->state();
        r.drive_qd[i] = EngineTester::device(engine(), i).reading().qd;
      }
      trace.push_back(r);
    }
  }
  void run(double seconds) { tick(static_cast<int>(std::lround(seconds / period()))); }
  // Ticks until a fault is latched (at most `timeout` s); the trace index of the fault tick,
  // or -1.
  int run_until_fault(double timeout) {
    const int n = static_cast<int>(std::lround(timeout / period()));
    for (int k = 0; k < n; ++k) {
      tick();
      if (trace.back().s.faults != 0) return static_cast<int>(trace.size()) - 1;
    }
    return -1;
  }
  // The simulated nodes' timers also run between the SYNCs (a master whose bus is off sends
  // none; the drives' heartbeat consumers must still time out).
  void poll_nodes(bool on) { poll_nodes_ = on; }

  // End the trial (ramped out), log a little more, close the session and read it back.
  void finish() {
    ASSERT_TRUE(engine().end_trial());
    for (int k = 0; k < 2000 && engine().snapshot().trial != 0; ++k) tick();
    ASSERT_EQ(engine().snapshot().trial, 0) << "the trial did not end";
    run(0.1);
    ASSERT_TRUE(session_.writer->close()) << session_.writer->failure_message();
    events = read_events(session_.dir());
    for (const auto& f : std::filesystem::directory_iterator(session_.dir()))
      if (f.path().extension() == ".csv" && f.path().filename() != "events.csv")
        for (const log::TickRow& r : read_rows(f.path())) rows.push_back(r);
    std::sort(rows.begin(), rows.end(), [](const log::TickRow& a, const log::TickRow& b) {
      return a.tick != b.tick ? a.tick < b.tick : a.exo < b.exo;
    });
  }

  const log::Event* find_event(log::EventKind kind, std::int64_t tick,
                               const std::string& prefix) const {
    for (const log::Event& e : events)
      if (e.kind == kind && (tick < 0 || e.tick == tick) &&
          std::string(e.text).rfind(prefix, 0) == 0)
        return &e;
    return nullptr;
  }

  std::vector<TickRecord> trace;
  std::vector<log::Event> events;
  std::vector<log::TickRow> rows;

 private:
  DyadConfig config_;
  LoggedSession session_;
  Rig rig_;
  bool poll_nodes_ = false;
};

// Prints a measured number for the report (the tests assert bounds, never timings of the host).
inline void report(const std::string& what, const std::string& value) {
  std::printf("[ measured ] %s: %s\n", what.c_str(), value.c_str());
}

// The reaction in the fault tick k of the trace (index), and how long the faulty exo took to be
// safe at the simulated drives: returns those ticks (0 = the fault tick itself).
//   faulty: the exo the fault belongs to, or kBothExos.
inline int expect_reaction(const FaultSession& f, int k, Reaction level, int faulty,
                           FaultKind kind) {
  EXPECT_GT(k, 0);
  if (k <= 0) return -1;
  const Snapshot& s = f.trace[k].s;
  const Snapshot& prev = f.trace[k - 1].s;
  EXPECT_EQ(s.level, level);
  if (faulty >= 0)
    EXPECT_NE(s.exo[faulty].faults & bit(kind), 0u) << "faults " << s.exo[faulty].faults;
  else
    EXPECT_NE(s.faults & bit(kind), 0u) << "faults " << s.faults;
  // Coupled up to the tick before, decoupled in this one.
  EXPECT_TRUE(prev.coupling_active);
  EXPECT_FALSE(all_zero(prev.exo[0].tau_int_desired));
  EXPECT_FALSE(s.coupling_active);
  for (int i = 0; i < kExos; ++i) EXPECT_TRUE(all_zero(s.exo[i].coupling_k)) << i;
  if (level >= Reaction::kStopExo) {
    for (int i = 0; i < kExos; ++i) EXPECT_TRUE(all_zero(s.exo[i].tau_int_desired)) << i;
  }
  // And from then on, as long as the trace goes (no recovery in it): no coupling, nothing of
  // the partner (a level 1 fade comes from the exo's own last torque, never from the partner).
  for (std::size_t n = k; n < f.trace.size(); ++n) {
    const Snapshot& t = f.trace[n].s;
    EXPECT_FALSE(t.coupling_active) << "tick " << n - k << " after the fault";
    for (int i = 0; i < kExos; ++i) {
      EXPECT_TRUE(all_zero(t.exo[i].coupling_k)) << "tick " << n - k << " exo " << i;
      if (level >= Reaction::kStopExo) {
        EXPECT_TRUE(all_zero(t.exo[i].tau_int_desired)) << "tick " << n - k << " exo " << i;
      }
    }
  }
  const bool damping = f.config().supervisor.stop_mode == StopMode::kDamping;
  int safe_after = -1;
  for (int i = 0; i < kExos; ++i) {
    const bool stops = level == Reaction::kStopBoth || (level == Reaction::kStopExo && i == faulty);
    EXPECT_EQ(s.exo[i].stopped, stops) << "exo " << i;
    if (!stops) {
      EXPECT_EQ(s.exo[i].torque, TorqueState::kEnabled) << "exo " << i << " keeps transparency";
      continue;
    }
    EXPECT_EQ(s.exo[i].torque, TorqueState::kStopped) << i;
    if (damping) {
      // Damping: -c qd per joint of the measured velocity, within the torque limit.
      for (int j = 0; j < 4; ++j)
        EXPECT_LE(std::abs(s.exo[i].motor_torque[j]),
                  f.config().exo[i].wecc.limits.torque_max[j] + 1e-9);
      EXPECT_EQ(f.trace[k + 3].s.exo[i].drive_state[0], canopen::Cia402State::OperationEnabled);
      safe_after = std::max(safe_after, 0);
      continue;
    }
    EXPECT_TRUE(all_zero(s.exo[i].motor_torque)) << "exo " << i << ": torque off in the tick";
    int safe = -1;
    for (int j = 0; j <= 3 && k + j < static_cast<int>(f.trace.size()) && safe < 0; ++j)
      if (f.trace[k + j].applied[i].isZero()) safe = j;
    EXPECT_GE(safe, 0) << "exo " << i << ": its drives still apply torque 3 ticks after the fault";
    safe_after = std::max(safe_after, safe);
  }
  return safe_after;
}

// The log: every tick from the first row to the last has one row per exo (nothing lost), no
// motor torque beyond the limit in any row or at the drives, the fault and the reaction in
// events.csv at the fault tick, the trial's start and end.
inline void expect_complete_log(const FaultSession& f, std::int64_t fault_tick, FaultKind kind,
                                int faulty, Reaction level) {
  ASSERT_FALSE(f.rows.empty());
  std::int64_t expected = f.rows.front().tick;
  for (std::size_t n = 0; n + 1 < f.rows.size(); n += 2) {
    ASSERT_EQ(f.rows[n].tick, expected) << "row " << n << ": a tick is missing from the log";
    ASSERT_EQ(f.rows[n + 1].tick, expected);
    ASSERT_EQ(f.rows[n].exo, 0);
    ASSERT_EQ(f.rows[n + 1].exo, 1);
    ++expected;
  }
  EXPECT_EQ(f.rows.size() % 2, 0u);
  EXPECT_GE(f.rows.back().tick, f.trace.back().s.tick - 1);  // up to the end
  for (const log::TickRow& r : f.rows)
    for (int j = 0; j < 4; ++j) {
      ASSERT_TRUE(std::isfinite(r.tau_motor[j])) << "tick " << r.tick;
      ASSERT_LE(std::abs(r.tau_motor[j]), f.config().exo[r.exo].wecc.limits.torque_max[j] + 1e-9)
          << "tick " << r.tick << " exo " << int{r.exo} << " joint " << j;
    }
  for (const TickRecord& t : f.trace)
    for (int i = 0; i < kExos; ++i)
      for (int j = 0; j < 4; ++j)
        ASSERT_LE(std::abs(t.applied[i][j]), f.config().exo[i].wecc.limits.torque_max[j] + 1e-9)
            << "tick " << t.s.tick;

  const log::Event* fault =
      f.find_event(log::EventKind::Fault, fault_tick, std::string(rule(kind).name) + ": ");
  ASSERT_NE(fault, nullptr) << "no '" << rule(kind).name << "' fault at tick " << fault_tick;
  EXPECT_EQ(fault->exo, faulty);
  char level_text[32];
  std::snprintf(level_text, sizeof level_text, "level %d", static_cast<int>(level));
  EXPECT_NE(f.find_event(log::EventKind::SafetyReaction, fault_tick, level_text), nullptr);
  EXPECT_NE(f.find_event(log::EventKind::TrialStart, -1, ""), nullptr);
  EXPECT_NE(f.find_event(log::EventKind::TrialEnd, -1, ""), nullptr);
  // The rows of the fault tick say what the snapshot said.
  for (const log::TickRow& r : f.rows)
    if (r.tick == fault_tick && level >= Reaction::kStopExo) {
      for (double v : r.tau_int_desired) EXPECT_EQ(v, 0.0);
    }
}

}  // namespace exodyad::engine::testing
