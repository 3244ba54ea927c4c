// The engine-backed ProtocolHost: protocols against the simulated dyad on the stepped
// clock, judged by the session folder they leave (events.csv, one CSV per trial, session.json).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "coupling/settings.hpp"
#include "engine/supervisor.hpp"
#include "hardware/hardware.hpp"
#include "host/engine_host.hpp"
#include "host/session_test_support.hpp"
#include "log/event.hpp"
#include "log/session_info.hpp"
#include "script/protocol_runner.hpp"
#include "script/script_test_support.hpp"

namespace exodyad::script {
namespace {

using test::TempDir;

using test::of_kind;
using test::read_events;
using test::read_trial;
using test::TrialCsv;

// A protocol against hw/sim-dyad.lua, stepped, into a fresh session folder.
struct HostRun {
  TempDir dir;
  HardwareDescription hw;
  std::ostringstream out;
  std::unique_ptr<EngineHost> host;
  RunResult result;

  // hw_text: a description of its own (the folder's), else hw/sim-dyad.lua.
  explicit HostRun(engine::TickProbe* probe = nullptr, const std::string& hw_text = {},
                   engine::ClockKind clock = engine::ClockKind::kStepped) {
    test::enter_source_dir();
    hw = load_hardware(hw_text.empty() ? std::filesystem::path("hw/sim-dyad.lua")
                                       : dir.write("hw.lua", hw_text));
    EngineHostOptions o;
    o.clock = clock;
    o.session.info.protocol_name = "host_test";
    o.session.out_dir = dir.path() / "session";
    o.out = &out;
    o.probe = probe;
    host = std::make_unique<EngineHost>(hw, std::move(o));
  }
  // Runs `text` as the protocol file (prompts answered as with --yes), then closes the session
  // as `exodyad run` does: a protocol error is logged first.
  void run(const std::string& text) {
    const auto file = dir.write("protocol.lua", text);
    RunOptions ro;
    ro.prompts = PromptMode::AssumeYes;
    ro.sandbox.print = [](std::string_view) {};
    result = run_protocol(file, *host, ro);
    if (result.status == RunStatus::Error) host->log_error(result.error);
    EXPECT_TRUE(host->finish());
  }
  std::filesystem::path session() const { return dir.path() / "session"; }
  double dt() const { return hw.dyad.period(); }
};

const double kRampK = coupling::RampRates{}.joint_k;  // Nm/rad per s, the coupling's default

TEST(EngineHost, TrialsRestsPromptsAndMarksMakeACompleteSessionFolder) {
  HostRun r;
  r.run(
      "protocol{ name = 'host_test' }\n"
      "trial{ name = 'soft', duration = 2, coupling = joint{ K = 30, C = 4 } }\n"
      "rest(0.5)\n"
      "mark('between the trials')\n"
      "prompt('Ready for the free trial?')\n"
      "trial{ name = 'free', duration = 1 }\n");
  ASSERT_EQ(r.result.status, RunStatus::Completed) << r.result.error;
  EXPECT_EQ(r.host->stop_reason(), EngineHost::Stop::kNone);

  const std::vector<log::Event> ev = read_events(r.session());
  // The protocol's order: trial 1, rest, mark, prompt and its answer, trial 2.
  std::vector<log::EventKind> order;
  for (const log::Event& e : ev)
    if (e.kind != log::EventKind::Info && e.kind != log::EventKind::ParamChange)
      order.push_back(e.kind);
  using K = log::EventKind;
  EXPECT_EQ(order, (std::vector<K>{K::TrialStart, K::TrialEnd, K::Rest, K::Mark, K::Prompt,
                                   K::Answer, K::TrialStart, K::TrialEnd}));
  EXPECT_STREQ(of_kind(ev, K::Mark)[0]->text, "between the trials");
  EXPECT_STREQ(of_kind(ev, K::Prompt)[0]->text, "Ready for the free trial?");
  const auto starts = of_kind(ev, K::TrialStart), ends = of_kind(ev, K::TrialEnd);
  ASSERT_EQ(starts.size(), 2u);
  ASSERT_EQ(ends.size(), 2u);
  EXPECT_STREQ(starts[0]->text, "soft");
  EXPECT_EQ(starts[1]->trial, 2);
  // The rest lasts 0.5 s of engine time: the next event (the mark) is 0.5 s after it.
  const log::Event& rest = *of_kind(ev, K::Rest)[0];
  EXPECT_NEAR(of_kind(ev, K::Mark)[0]->time - rest.time, 0.5, 1.5 * r.dt());

  // One row per tick per exo, A then B with the same tick, from the trial's start to its end.
  const TrialCsv soft = read_trial(r.session() / log::trial_file_name(1, "soft"));
  const std::int64_t ticks = ends[0]->tick - starts[0]->tick + 1;
  ASSERT_EQ(soft.rows.size(), static_cast<std::size_t>(2 * ticks));
  for (std::size_t i = 0; i < soft.rows.size(); i += 2) {
    ASSERT_EQ(soft.rows[i][soft.column("exo")], "A");
    ASSERT_EQ(soft.rows[i + 1][soft.column("exo")], "B");
    ASSERT_EQ(soft.rows[i][soft.column("tick")], soft.rows[i + 1][soft.column("tick")]);
    ASSERT_EQ(soft.number(i, "tick"), static_cast<double>(starts[0]->tick) + i / 2.0);
  }
  // 2 s of coupling, then the ramp out of K = 30 at kRampK: 30 / 50 = 0.6 s more.
  EXPECT_NEAR(ticks * r.dt(), 2.0 + 30 / kRampK, 0.05);

  // The coupling ramps in and out: K never jumps by more than the ramp rate per tick, reaches
  // the protocol's 30 Nm/rad on every joint, and ends at zero. tau_B = -tau_A: both users'
  // channels report the same gains.
  double k_max = 0;
  for (const char* joint : {"hip_l", "knee_l", "hip_r", "knee_r"}) {
    const std::string col = std::string("coupling_k_") + joint;
    double prev = 0;
    for (std::size_t i = 0; i < soft.rows.size(); i += 2) {
      const double k = soft.number(i, col);
      EXPECT_LE(std::abs(k - prev), kRampK * r.dt() * (1 + 1e-9) + 1e-12) << col << " row " << i;
      EXPECT_DOUBLE_EQ(soft.number(i + 1, col), k);
      k_max = std::max(k_max, k);
      prev = k;
    }
    EXPECT_EQ(prev, 0.0) << col;
  }
  EXPECT_DOUBLE_EQ(k_max, 30.0);
  const TrialCsv free = read_trial(r.session() / log::trial_file_name(2, "free"));
  ASSERT_FALSE(free.rows.empty());
  for (std::size_t i = 0; i < free.rows.size(); ++i)
    ASSERT_EQ(free.number(i, "coupling_k_hip_l"), 0.0);
  // 1 s with no coupling to ramp out: 333 ticks (+1 for the end's tick).
  EXPECT_NEAR(static_cast<double>(free.rows.size()) / 2 * r.dt(), 1.0, 3 * r.dt());

  // session.json: both trials, ended, with their planned durations and row counts.
  const log::SessionFile s = log::read_session_json(r.session() / "session.json");
  ASSERT_EQ(s.trials.size(), 2u);
  EXPECT_TRUE(s.end.closed);
  EXPECT_EQ(s.end.rows_dropped, 0u);
}

TEST(EngineHost, ALuaErrorMidTrialRampsTheCouplingOutAndLeavesACompleteLog) {
  HostRun r;
  r.run(
      "protocol{ name = 'host_test' }\n"
      "trial{ name = 'hard', duration = 5, coupling = joint{ K = 70, C = 10 },\n"
      "       every = 1, each = function() error('the callback broke') end }\n"
      "trial{ name = 'never', duration = 1 }\n");
  ASSERT_EQ(r.result.status, RunStatus::Error);
  EXPECT_NE(r.result.error.find("protocol.lua:3:"), std::string::npos) << r.result.error;
  EXPECT_NE(r.result.error.find("the callback broke"), std::string::npos) << r.result.error;
  EXPECT_EQ(r.host->stop_reason(), EngineHost::Stop::kNone);  // no fault: a clean ramp out

  const std::vector<log::Event> ev = read_events(r.session());
  bool logged = false;
  for (const log::Event& e : ev)
    logged = logged || (e.kind == log::EventKind::Info &&
                        std::string(e.text).find("the callback broke") != std::string::npos);
  EXPECT_TRUE(logged) << "the error is in events.csv";
  ASSERT_EQ(of_kind(ev, log::EventKind::TrialStart).size(), 1u);  // the run ended there
  ASSERT_EQ(of_kind(ev, log::EventKind::TrialEnd).size(), 1u);
  for (const log::Event& e : ev) EXPECT_NE(e.kind, log::EventKind::Fault) << e.text;

  // The trial ended at the first callback (1 s in, K ramped up to 50 by then), not at 5 s, and
  // the gains fell back to zero at the ramp rate: 50 / 50 = 1 s.
  const TrialCsv hard = read_trial(r.session() / log::trial_file_name(1, "hard"));
  ASSERT_FALSE(hard.rows.empty());
  double prev = 0, k_max = 0;
  for (std::size_t i = 0; i < hard.rows.size(); i += 2) {
    const double k = hard.number(i, "coupling_k_knee_l");
    EXPECT_LE(std::abs(k - prev), kRampK * r.dt() * (1 + 1e-9) + 1e-12) << "row " << i;
    k_max = std::max(k_max, k);
    prev = k;
  }
  EXPECT_EQ(prev, 0.0);
  EXPECT_NEAR(k_max, kRampK * 1.0, kRampK * 2 * r.dt());
  EXPECT_NEAR(static_cast<double>(hard.rows.size()) / 2 * r.dt(), 2.0, 0.05);
  EXPECT_TRUE(log::read_session_json(r.session() / "session.json").end.closed);
}

// Ctrl-C as the signal handler delivers it, at 1.5 s into a trial.
class InterruptAt final : public engine::TickProbe {
 public:
  explicit InterruptAt(double t) : t_(t) {}
  void after_read(int exo, devices::X2Reading&) override {
    if (host != nullptr && exo == 0 && host->now() >= t_ && host->interrupts() == 0)
      host->interrupt(false);
  }
  EngineHost* host = nullptr;

 private:
  double t_;
};

TEST(EngineHost, AnInterruptEndsTheTrialWithARampAndCancelsTheRun) {
  // Start-up takes about 2 s of engine time (zeroing, torque enable): 3.5 s is well inside the
  // trial, after K reached 70 (1.4 s of ramp).
  InterruptAt probe(5.0);
  HostRun s(&probe);
  probe.host = s.host.get();
  s.run(
      "protocol{ name = 'host_test' }\n"
      "trial{ name = 'hard', duration = 30, coupling = joint{ K = 70, C = 10 } }\n"
      "trial{ name = 'never', duration = 1 }\n");
  EXPECT_EQ(s.result.status, RunStatus::Cancelled);
  EXPECT_EQ(s.host->stop_reason(), EngineHost::Stop::kInterrupted);
  const std::vector<log::Event> ev = read_events(s.session());
  ASSERT_EQ(of_kind(ev, log::EventKind::TrialStart).size(), 1u);
  ASSERT_EQ(of_kind(ev, log::EventKind::TrialEnd).size(), 1u);
  const TrialCsv hard = read_trial(s.session() / log::trial_file_name(1, "hard"));
  ASSERT_FALSE(hard.rows.empty());
  double k_max = 0;
  for (std::size_t i = 0; i < hard.rows.size(); i += 2)
    k_max = std::max(k_max, hard.number(i, "coupling_k_hip_l"));
  EXPECT_DOUBLE_EQ(k_max, 70.0);
  EXPECT_EQ(hard.number(hard.rows.size() - 2, "coupling_k_hip_l"), 0.0);
  // Ended at 5 s of engine time plus the ramp out (70 / 50 = 1.4 s), not after 30 s.
  EXPECT_NEAR(hard.number(hard.rows.size() - 1, "time"), 5.0 + 70 / kRampK, 0.05);
  for (const log::Event& e : ev) EXPECT_NE(e.kind, log::EventKind::Fault) << e.text;
}

// User B's e-stop pressed from engine time `t` on.
class EstopAt final : public engine::TickProbe {
 public:
  explicit EstopAt(double t) : t_(t) {}
  void after_read(int exo, devices::X2Reading& reading) override {
    if (host != nullptr && exo == 1 && host->now() >= t_) reading.estop_pressed = true;
  }
  EngineHost* host = nullptr;

 private:
  double t_;
};

TEST(EngineHost, AFaultStopsTheRunAndSaysWhich) {
  EstopAt probe(5.0);  // 3 s into the trial (start-up: about 2 s)
  HostRun r(&probe);
  probe.host = r.host.get();
  r.run(
      "protocol{ name = 'host_test' }\n"
      "trial{ name = 'hard', duration = 30, coupling = joint{ K = 70, C = 10 } }\n"
      "trial{ name = 'never', duration = 1 }\n");
  EXPECT_NE(r.result.status, RunStatus::Completed);
  EXPECT_EQ(r.host->stop_reason(), EngineHost::Stop::kFault);  // exodyad run: exit status 4
  const std::string why = r.host->stop_message();
  EXPECT_NE(why.find(engine::rule(engine::FaultKind::kEmergencyStop).name), std::string::npos)
      << why;
  const std::vector<log::Event> ev = read_events(r.session());
  ASSERT_FALSE(of_kind(ev, log::EventKind::Fault).empty());
  EXPECT_GE(of_kind(ev, log::EventKind::Fault)[0]->time, 5.0);
  EXPECT_EQ(of_kind(ev, log::EventKind::TrialStart).size(), 1u);  // 'never' did not begin
  EXPECT_TRUE(log::read_session_json(r.session() / "session.json").end.closed);
}

// state() shows each user's dead-man switch and e-stop and the latched faults, in the dry run
// (the virtual clock's) as on the engine (the simulated handle: the dead-man switch held).
TEST(EngineHost, StateShowsTheHandlesAndTheFaults) {
  HostRun r;
  r.run(
      "protocol{ name = 'host_test' }\n"
      "trial{ name = 'look', duration = 1, every = 0.5, each = function(st)\n"
      "  for _, u in ipairs({ st.A, st.B }) do\n"
      "    if u.dead_man ~= 'held' or u.estop ~= 'released' or #st.faults ~= 0 then\n"
      "      error(u.dead_man .. ' ' .. u.estop .. ' ' .. #st.faults)\n"
      "    end\n"
      "  end\n"
      "end }\n");
  EXPECT_EQ(r.result.status, RunStatus::Completed) << r.result.error;
}

TEST(EngineHost, NothingStartsBeforeTheProtocolPassedItsDryRun) {
  HostRun r;
  const auto file =
      r.dir.write("bad.lua",
                  "protocol{ name = 'host_test' }\n"
                  "trial{ name = 'ok', duration = 1 }\n"
                  "trial{ name = 'stiff', duration = 1, coupling = joint{ K = 5000 } }\n");
  RunOptions ro;
  ro.prompts = PromptMode::AssumeYes;
  const RunResult res = run_checked(file, *r.host, ro);
  EXPECT_EQ(res.status, RunStatus::Error);
  EXPECT_TRUE(res.dry_run);
  EXPECT_NE(res.error.find("bad.lua:3:"), std::string::npos) << res.error;
  EXPECT_FALSE(r.host->started());
  EXPECT_FALSE(r.host->engine().started_up());
  EXPECT_TRUE(r.host->finish());
}

// Two masters on one bus would fight over its nodes: the second host on the same interfaces is
// refused before its session folder exists (flock is per open file, so two hosts in one process
// conflict as two processes would).
TEST(EngineHost, ASecondHostOnTheSameBusesIsRefusedBeforeItsFolderExists) {
  test::enter_source_dir();
  TempDir dir;
  HardwareDescription hw = load_hardware("hw/vcan-dyad.lua");
  const std::string a = "xa" + std::to_string(::getpid()), b = "xb" + std::to_string(::getpid());
  hw.dyad.exo[0].hw.can_interface = a;
  hw.dyad.exo[1].hw.can_interface = b;
  std::ostringstream out;
  const auto options = [&](const char* folder) {
    EngineHostOptions o;
    o.clock = engine::ClockKind::kRealTime;
    o.session.info.protocol_name = "bus_lock";
    o.session.out_dir = dir.path() / folder;
    o.out = &out;
    return o;
  };
  auto first = std::make_unique<EngineHost>(hw, options("first"));
  EXPECT_TRUE(std::filesystem::exists(bus_lock_path(a)));
  EXPECT_TRUE(std::filesystem::exists(bus_lock_path(b)));
  try {
    EngineHost second(hw, options("second"));
    ADD_FAILURE() << "a second master on " << a;
  } catch (const HostError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("CAN interface '" + a +
                                              "' is in use by another exodyad run (pid " +
                                              std::to_string(::getpid()) + "): one master per bus",
                                          0),
              0u)
        << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "second"));
  // One exo's bus is enough to refuse (this one is free, and locked first: names in order).
  hw.dyad.exo[0].hw.can_interface = "xa0" + std::to_string(::getpid());
  EXPECT_THROW(EngineHost(hw, options("third")), HostError);
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "third"));
  EXPECT_FALSE(std::filesystem::exists(bus_lock_path(hw.dyad.exo[0].hw.can_interface)))
      << "a refused host keeps no lock";
  // Released with the host.
  EXPECT_TRUE(first->finish());
  first.reset();
  EXPECT_FALSE(std::filesystem::exists(bus_lock_path(a)));
  hw.dyad.exo[0].hw.can_interface = a;
  EXPECT_NO_THROW(EngineHost(hw, options("fourth")));
}

TEST(EngineHost, BusLockNamesEscapeWhatAFileNameShouldNotHold) {
  const std::string name = bus_lock_path("can0").filename().string();
  EXPECT_EQ(name, "exodyad-can0.lock");
  EXPECT_EQ(bus_lock_path("a/b c").filename().string(), "exodyad-a%2Fb%20c.lock");
  EXPECT_NE(bus_lock_path("a_b"), bus_lock_path("a%5Fb"));
}

// A bound the description overrides is said before anything moves and is in events.csv.
TEST(EngineHost, SafetyOverridesArePrintedAndLoggedAtStart) {
  HostRun r(
      nullptr,
      "return {\n  supervisor = { tilt_max = 60 },\n"
      "  overrides = { ['supervisor.tilt_max'] = 'a test: the simulated users never fall' },\n"
      "}\n");
  r.run("protocol{ name = 'host_test' }\ntrial{ name = 'walk', duration = 0.5 }\n");
  ASSERT_EQ(r.result.status, RunStatus::Completed) << r.result.error;
  const std::string line =
      "safety override: supervisor.tilt_max: a test: the simulated users never fall";
  EXPECT_NE(r.out.str().find(line + "\n"), std::string::npos) << r.out.str();
  int logged = 0;
  for (const log::Event& e : read_events(r.session()))
    logged += e.kind == log::EventKind::Info && std::string(e.text) == line ? 1 : 0;
  EXPECT_EQ(logged, 1);
}

// Ipopt is the reference on the stepped clock; in real time the host refuses it with the key's
// line, before the session folder exists.
TEST(EngineHost, IpoptRunsOnTheSteppedClockAndIsRefusedInRealTimeBeforeTheFolderExists) {
  const std::string ipopt = "return {\n  A = { wecc = { solver = 'ipopt' } },\n}\n";
  try {
    HostRun r(nullptr, ipopt, engine::ClockKind::kRealTime);
    ADD_FAILURE() << "ipopt accepted in real time";
  } catch (const ScriptError& e) {
    EXPECT_NE(std::string(e.what()).find("hw.lua:2: dyad: exo A: wecc.solver: \"ipopt\" cannot "
                                         "run the loop in real time"),
              std::string::npos)
        << e.what();
  }
  // (HostRun's folder is gone with it; a fresh one shows what the failed host left: nothing.)
  TempDir dir;
  const std::filesystem::path session = dir.path() / "session";
  EngineHostOptions o;
  o.clock = engine::ClockKind::kRealTime;
  o.session.out_dir = session;
  const HardwareDescription hw = load_hardware(dir.write("hw.lua", ipopt));
  EXPECT_THROW(EngineHost(hw, std::move(o)), ScriptError);
  EXPECT_FALSE(std::filesystem::exists(session));

  HostRun stepped(nullptr, ipopt);
  stepped.run("protocol{ name = 'host_test' }\ntrial{ name = 'walk', duration = 0.3 }\n");
  EXPECT_EQ(stepped.result.status, RunStatus::Completed) << stepped.result.error;
}

// Every session's session.json holds the loop's timing, as the host recorded it at the end: on
// the stepped clock the tick times without any lateness, in real time with it and with what the
// loop thread was granted.
void expect_recorded(const HostRun& r, bool stepped) {
  const log::SessionFile s = log::read_session_json(r.session() / "session.json");
  ASSERT_TRUE(s.loop_timing) << "no loop_timing in session.json";
  ASSERT_TRUE(r.host->loop_timing());
  const log::LoopTiming& t = *s.loop_timing;
  EXPECT_EQ(t.stepped, stepped);
  EXPECT_EQ(t.ticks, static_cast<std::uint64_t>(r.host->engine().snapshot().tick + 1));
  EXPECT_GT(t.ticks, 0u);
  EXPECT_EQ(t.compute.counts, r.host->loop_timing()->compute.counts);
  std::vector<const log::TimingDistribution*> dists{&t.compute};
  if (stepped) {
    EXPECT_FALSE(t.lateness);
  } else {
    ASSERT_TRUE(t.lateness);
    dists.push_back(&*t.lateness);
  }
  for (const log::TimingDistribution* d : dists) {
    std::uint64_t sum = 0;
    for (const std::uint64_t n : d->counts) sum += n;
    EXPECT_EQ(sum, t.ticks);
    EXPECT_EQ(d->count, t.ticks);
    EXPECT_LE(d->p50_us, d->p99_us);
    EXPECT_LE(d->p99_us, d->p999_us);
    EXPECT_LE(d->p999_us, d->max_us);
  }
}

TEST(EngineHost, SessionJsonHoldsTheLoopTimingOnTheSteppedClock) {
  HostRun r;
  r.run("protocol{ name = 'host_test' }\ntrial{ name = 'walk', duration = 0.5 }\n");
  ASSERT_EQ(r.result.status, RunStatus::Completed) << r.result.error;
  expect_recorded(r, /*stepped=*/true);
}

TEST(EngineHost, SessionJsonHoldsTheLoopTimingInRealTime) {
  HostRun r(nullptr,
            "return {\n  realtime = { priority = 0, lock_memory = false },\n"
            "  supervisor = { max_overruns = 31 },\n"
            "  A = { strain_zeroing_time = 0.05 }, B = { strain_zeroing_time = 0.05 },\n}\n",
            engine::ClockKind::kRealTime);
  r.run("protocol{ name = 'host_test' }\ntrial{ name = 'walk', duration = 0.3 }\n");
  ASSERT_EQ(r.result.status, RunStatus::Completed) << r.result.error;
  expect_recorded(r, /*stepped=*/false);
  const log::SessionFile s = log::read_session_json(r.session() / "session.json");
  EXPECT_FALSE(s.loop_timing->sched_fifo);
  EXPECT_EQ(s.loop_timing->real_time.rfind("real-time: SCHED_OTHER", 0), 0u)
      << s.loop_timing->real_time;
}

}  // namespace
}  // namespace exodyad::script
