// `exodyad run`, running the built binary: the paper's session (shortened) into a
// complete session folder on the stepped clock, bad input that exits 3 before anything exists or
// moves, and Ctrl-C of a real-time run.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>

#include <chrono>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli/run_child.hpp"
#include "host/session_test_support.hpp"
#include "log/csv.hpp"
#include "log/event.hpp"
#include "log/session_info.hpp"
#include "log/sha256.hpp"
#include "script/script_test_support.hpp"

namespace exodyad::script {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

using test::Child;
using test::of_kind;
using test::read_events;
using test::read_trial;
using test::slurp;
using test::TrialCsv;

// protocols/ copied with every trial 2 s long and every rest 1 s: the paper's session in its
// order, with its prompts, wait_cycles and includes, in a few seconds of engine time.
fs::path shortened_session(const TempDir& dir) {
  const fs::path root = dir.path() / "protocols";
  fs::copy(fs::path(EXODYAD_SOURCE_DIR) / "protocols", root, fs::copy_options::recursive);
  const std::regex duration(R"(duration = \d+)"), rest(R"(rest\(\d+\))");
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (entry.path().extension() != ".lua") continue;
    std::string text = slurp(entry.path());
    text = std::regex_replace(text, duration, "duration = 2");
    text = std::regex_replace(text, rest, "rest(1)");
    std::ofstream(entry.path()) << text;
  }
  return root / "icorr2023.lua";
}

TEST(RunCli, ThePapersSessionMakesACompleteSessionFolder) {
  test::enter_source_dir();
  TempDir dir;
  const fs::path protocol = shortened_session(dir);
  const fs::path session = dir.path() / "session";
  Child run(dir, {"run", protocol.string(), "--fast", "--yes", "--no-display", "--out",
                  session.string()});
  ASSERT_EQ(run.wait(), 0) << run.err();
  EXPECT_NE(run.out().find("session complete: " + session.string()), std::string::npos)
      << run.out();
  // The loop's timing: one line just before, the record in session.json (stepped: no lateness).
  const std::regex timing_line(
      "\nloop timing: stepped clock, [0-9]+ ticks of 3 ms; no start lateness \\(simulated "
      "time\\); tick time p50 [^;]+, p99 [^;]+, max [^;]+; 0 overruns, 0 skipped "
      "periods\nsession complete: ");
  EXPECT_TRUE(std::regex_search(run.out(), timing_line)) << run.out();

  // The conditions in the paper's order, each with its coupling (session.json) and its rows.
  struct Want {
    const char* name;
    double k;   // joint K, Nm/rad
    double ky;  // task K_y, N/m
  };
  const Want want[] = {{"nc", 0, 0},
                       {"soft", 30, 0},
                       {"hard", 70, 0},
                       {"hard_hip30", 70, 0},
                       {"hard_knee20", 70, 0},
                       {"unidirectional", 100, 0},
                       {"task_unidirectional", 0, 250}};
  const log::SessionFile s = log::read_session_json(session / "session.json");
  EXPECT_TRUE(s.end.closed);
  EXPECT_EQ(s.end.rows_dropped, 0u);
  EXPECT_EQ(s.info.protocol_name, "icorr2023");
  ASSERT_TRUE(s.loop_timing);
  EXPECT_TRUE(s.loop_timing->stepped);
  EXPECT_FALSE(s.loop_timing->lateness);
  EXPECT_NE(run.out().find(std::to_string(s.loop_timing->ticks) + " ticks of 3 ms"),
            std::string::npos);
  ASSERT_EQ(s.trials.size(), std::size(want));
  const std::vector<log::Event> ev = read_events(session);
  const auto starts = of_kind(ev, log::EventKind::TrialStart);
  const auto ends = of_kind(ev, log::EventKind::TrialEnd);
  ASSERT_EQ(starts.size(), std::size(want));
  ASSERT_EQ(ends.size(), std::size(want));
  for (std::size_t i = 0; i < std::size(want); ++i) {
    const log::TrialRecord& t = s.trials[i];
    EXPECT_EQ(t.info.name, want[i].name);
    EXPECT_STREQ(starts[i]->text, want[i].name);
    EXPECT_EQ(t.info.coupling.gains.k[0], want[i].k) << want[i].name;
    EXPECT_EQ(t.info.coupling.gains.task_k[1], want[i].ky) << want[i].name;
    EXPECT_DOUBLE_EQ(t.info.planned_duration, 2.0);
    // One row per tick per exo from the trial's start to its end (ramp out included), A then B.
    const TrialCsv csv = read_trial(session / t.file);
    ASSERT_EQ(csv.rows.size(), static_cast<std::size_t>(2 * (ends[i]->tick - starts[i]->tick + 1)))
        << want[i].name;
    EXPECT_EQ(csv.rows.size(), t.rows) << want[i].name;
    EXPECT_EQ(csv.rows.back()[csv.column("exo")], "B");
    EXPECT_EQ(csv.number(csv.rows.size() - 1, "coupling_k_hip_l"), 0.0)
        << want[i].name << ": ramped out";
  }
  // Prompts answered (--yes), rests in between, the closing mark.
  EXPECT_EQ(of_kind(ev, log::EventKind::Prompt).size(), 7u);
  EXPECT_EQ(of_kind(ev, log::EventKind::Answer).size(), 7u);
  EXPECT_EQ(of_kind(ev, log::EventKind::Rest).size(), 6u);
  ASSERT_EQ(of_kind(ev, log::EventKind::Mark).size(), 1u);
  EXPECT_STREQ(of_kind(ev, log::EventKind::Mark)[0]->text, "session complete");
  EXPECT_TRUE(of_kind(ev, log::EventKind::Fault).empty());

  // Every condition file the session included, in the order it was loaded, with the text the
  // run loaded and its SHA-256, beside the top-level protocol's.
  const char* const included[] = {"no_connection",
                                  "soft",
                                  "hard",
                                  "hard_hip_neutral",
                                  "hard_knee_neutral",
                                  "unidirectional_feedback",
                                  "task_unidirectional"};
  ASSERT_EQ(s.includes.size(), std::size(included));
  for (std::size_t i = 0; i < std::size(included); ++i) {
    const fs::path file =
        protocol.parent_path() / "conditions" / (included[i] + std::string(".lua"));
    const std::string text = slurp(file);
    EXPECT_EQ(s.includes[i].path, file.lexically_normal().string());
    EXPECT_EQ(s.includes[i].source, text) << file;
    EXPECT_EQ(s.includes[i].sha256, log::sha256_hex(text)) << file;
  }
}

TEST(RunCli, AnInvalidProtocolExitsThreeAndWritesNoSessionFolder) {
  test::enter_source_dir();
  TempDir dir;
  const fs::path session = dir.path() / "session";
  Child run(dir, {"run", "tests/script/bad/k_beyond_limit.lua", "--fast", "--yes", "--out",
                  session.string()});
  EXPECT_EQ(run.wait(), 3);
  EXPECT_EQ(
      run.err().rfind("tests/script/bad/k_beyond_limit.lua:2: trial 'soft': coupling.hip.K:", 0),
      0u)
      << run.err();
  EXPECT_FALSE(fs::exists(session));
  EXPECT_EQ(run.out(), "");
}

TEST(RunCli, APromptWithoutATerminalNeedsYesAndNothingStarts) {
  test::enter_source_dir();
  TempDir dir;
  const fs::path session = dir.path() / "session";
  Child run(dir, {"run", "protocols/icorr2023.lua", "--fast", "--out", session.string()});
  EXPECT_EQ(run.wait(), 3);
  EXPECT_EQ(run.err().rfind("protocols/icorr2023.lua:27: prompt(", 0), 0u) << run.err();
  EXPECT_FALSE(fs::exists(session));
}

TEST(RunCli, AnInvalidHardwareDescriptionExitsThreeBeforeAnythingExists) {
  test::enter_source_dir();
  TempDir dir;
  const fs::path session = dir.path() / "session";
  // Real exos (nothing may touch can0 when the description is wrong): a typo on line 3.
  const fs::path hw =
      dir.write("lab.lua",
                "return {\n  A = { can_interface = 'can0', imu_interface = 'can1' },\n"
                "  B = { can_interface = 'can2', imu_interface = 'can3', bitrat = 1 },\n"
                "}\n");
  Child run(dir, {"run", "protocols/conditions/soft.lua", "--yes", "--hw", hw.string(), "--out",
                  session.string()});
  EXPECT_EQ(run.wait(), 3);
  EXPECT_EQ(run.err().rfind(hw.string() + ":3: B: unknown key 'bitrat'", 0), 0u) << run.err();
  EXPECT_FALSE(fs::exists(session));
  EXPECT_EQ(run.out(), "");
  // --fast on real exos is a usage error (2), also before anything exists.
  Child fast(dir, {"run", "protocols/conditions/soft.lua", "--yes", "--fast", "--hw",
                   "hw/lab-dyad.lua", "--out", session.string()});
  EXPECT_EQ(fast.wait(), 2);
  EXPECT_NE(fast.err().find("--fast needs the simulated dyad"), std::string::npos) << fast.err();
  EXPECT_FALSE(fs::exists(session));
}

// Ipopt is for the stepped clock: a real-time run refuses it with the key's line, before the
// session folder exists (and a description of real exos at load, as `check` does).
TEST(RunCli, IpoptInRealTimeExitsThreeBeforeTheFolderExists) {
  test::enter_source_dir();
  TempDir dir;
  const fs::path session = dir.path() / "session";
  const fs::path hw = dir.write("sim.lua", "return {\n  B = { wecc = { solver = 'ipopt' } },\n}\n");
  Child run(dir, {"run", "protocols/conditions/soft.lua", "--yes", "--hw", hw.string(), "--out",
                  session.string()});
  EXPECT_EQ(run.wait(), 3);
  EXPECT_NE(run.err().find(hw.string() + ":2: dyad: exo B: wecc.solver: \"ipopt\" cannot run the "
                                         "loop in real time"),
            std::string::npos)
      << run.err();
  EXPECT_FALSE(fs::exists(session));
  const fs::path lab =
      dir.write("lab.lua",
                "return {\n  A = { can_interface = 'can0', imu_interface = 'can1' },\n"
                "  B = { can_interface = 'can2', imu_interface = 'can3', wecc = { solver = 'ipopt' "
                "} },\n}\n");
  Child check(dir, {"check", "protocols/conditions/soft.lua", "--hw", lab.string()});
  EXPECT_EQ(check.wait(), 3);
  EXPECT_NE(check.err().find(lab.string() + ":3: dyad: exo B: wecc.solver: \"ipopt\""),
            std::string::npos)
      << check.err();
}

// ---------------------------------------------------------------- hostile inputs

struct Refusal {
  int status = -1;
  std::string out, err;
};

// `exodyad run ARGS` twice, from an empty working directory: with --out (that folder must not
// exist afterwards) and without (no sessions/ may appear). Paths in ARGS are absolute. Returns
// the first run's outcome; both must agree on the exit status.
Refusal refused_run(const std::vector<std::string>& args) {
  TempDir dir;
  const fs::path work = dir.path() / "work";
  fs::create_directories(work);
  const fs::path session = dir.path() / "session";
  std::vector<std::string> with_out = args;
  with_out.insert(with_out.begin(), "run");
  std::vector<std::string> without_out = with_out;
  with_out.insert(with_out.end(), {"--out", session.string()});
  Refusal r;
  {
    Child run(dir, with_out, work);
    r.status = run.wait_at_most(std::chrono::seconds(60));
    r.out = run.out();
    r.err = run.err();
  }
  Child again(dir, without_out, work);
  EXPECT_EQ(again.wait_at_most(std::chrono::seconds(60)), r.status) << again.err();
  EXPECT_FALSE(fs::exists(session)) << "a session folder was created: " << r.err;
  EXPECT_FALSE(fs::exists(work / "sessions")) << "a session folder was created: " << again.err();
  EXPECT_EQ(r.out, "");
  return r;
}

const fs::path kSource = EXODYAD_SOURCE_DIR;
const std::string kSoft = (kSource / "protocols/conditions/soft.lua").string();

TEST(RunCliHostile, ProtocolsThatAreNoTextFilesAreRefusedBeforeAnyFolder) {
  TempDir dir;
  const fs::path fifo = dir.path() / "fifo.lua";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  fs::create_directories(dir.path() / "folder.lua");
  const fs::path latin1_name = dir.write("caf\xe9.lua", "trial{ name = 'a', duration = 1 }\n");
  const std::string latin1 = (kSource / "tests/script/bad/latin1_comment.lua").string();
  const struct {
    std::string protocol, message;
  } cases[] = {
      {latin1, latin1 + ":2: not UTF-8 text: byte 0xe9 at column 36"},
      {latin1_name.string(), "caf\\xe9.lua: the file's name is not UTF-8"},
      {(dir.path() / "folder.lua").string(), "folder.lua: is a folder; give the protocol file"},
      {fifo.string(), "fifo.lua: is not a regular file (a FIFO, a socket or a device)"},
      {"/dev/zero", "/dev/zero: is not a regular file (a FIFO, a socket or a device)"},
  };
  for (const auto& c : cases) {
    const Refusal r = refused_run({c.protocol, "--fast", "--yes"});
    EXPECT_EQ(r.status, 3) << c.protocol << ": " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
  }
}

TEST(RunCliHostile, DescriptionsAndTheirFilesAreCheckedBeforeAnyFolder) {
  TempDir dir;
  const fs::path fifo = dir.path() / "fifo.lua";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string deep = "<robot name='x2'>";
  for (int i = 0; i < 100000; ++i) deep += "<link>";
  dir.write("deep.urdf", deep);
  const fs::path deep_hw = dir.write("deep.lua", "return { urdf = 'deep.urdf' }\n");
  const fs::path outside =
      dir.write("outside.lua", "return { simulator = { A = { user = '/etc/passwd' } } }\n");
  const fs::path overloaded =
      dir.write("overloaded.lua", "return {\n  rate_hz = 1000,\n  A = { bitrate = 125000 },\n}\n");
  const fs::path shell =
      dir.write("shell.lua",
                "return {\n  A = { can_interface = 'can0;reboot', imu_interface = 'can1' },\n"
                "  B = { can_interface = 'can2', imu_interface = 'can3' },\n}\n");
  const struct {
    fs::path hw;
    std::string message;
  } cases[] = {
      {fifo, "fifo.lua: is not a regular file"},
      {"/dev/zero", "/dev/zero: is not a regular file"},
      {deep_hw, "deep.lua:1: urdf: "},
      {outside,
       "outside.lua:1: simulator.A.user: '/etc/passwd' is outside the description's "
       "folder"},
      {shell, "shell.lua:2: A.can_interface: \"can0;reboot\" is not a network interface name"},
      {overloaded, "overloaded.lua: bus_load_ceiling: exo A's main channel would carry "},
  };
  for (const auto& c : cases) {
    const Refusal r = refused_run({kSoft, "--yes", "--hw", c.hw.string()});
    EXPECT_EQ(r.status, 3) << c.hw << ": " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("root:"), std::string::npos) << "a refused file was shown: " << r.err;
  }
}

TEST(RunCliHostile, DisplayOptionsAreRefusedBeforeAnyFolder) {
  TempDir dir;
  for (const auto& [option, value] :
       {std::pair{"--display-bind", "999.1.1.1"}, std::pair{"--display-allow", "10.0.0.0/33"}}) {
    const Refusal r = refused_run({kSoft, "--fast", "--yes", option, value});
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_NE(r.err.find(value), std::string::npos) << r.err;
  }
  // An address of no interface of this machine (TEST-NET-1): the page of a trial with visual
  // feedback could not be served, so the run is an environment failure before it begins.
  const fs::path protocol =
      dir.write("feedback.lua", "trial{ name = 'f', duration = 1, feedback = { user = 'A' } }\n");
  const Refusal r = refused_run({protocol.string(), "--yes", "--display-bind", "192.0.2.1"});
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.err.find("display: cannot listen on 192.0.2.1:8088: "), std::string::npos) << r.err;
}

TEST(RunCliHostile, WhatAProtocolPrintsCannotDriveTheTerminal) {
  test::enter_source_dir();
  TempDir dir;
  const fs::path protocol = dir.write("p.lua",
                                      "print('\\27[2J\\27[Hchecks passed\\nsecond line')\n"
                                      "trial{ name = 'a', duration = 0.1 }\n");
  Child run(dir, {"run", protocol.string(), "--fast", "--yes", "--no-display", "--out",
                  (dir.path() / "session").string()});
  EXPECT_EQ(run.wait(), 0) << run.err();
  const std::string out = run.out();
  EXPECT_EQ(out.find('\x1b'), std::string::npos) << out;
  EXPECT_NE(out.find("] \\x1b[2J\\x1b[Hchecks passed\n             second line\n"),
            std::string::npos)
      << out;
  // A message quoting the protocol's text.
  const fs::path failing = dir.write("e.lua", "error('\\27[31mfake')\n");
  Child fail(
      dir, {"run", failing.string(), "--fast", "--yes", "--out", (dir.path() / "other").string()});
  EXPECT_EQ(fail.wait(), 3);
  EXPECT_EQ(fail.err(), failing.string() + ":1: \\x1b[31mfake\n");
}

// A real-time run of the simulated dyad, interrupted during its trial by `signals` SIGINTs.
struct Interrupted {
  int status = -1;
  std::string out, err;
  std::vector<log::Event> events;
  log::SessionFile session;
  TrialCsv trial;
};
Interrupted interrupt_real_time_run(int signals) {
  test::enter_source_dir();
  TempDir dir;
  const fs::path session = dir.path() / "session";
  const fs::path hw = test::tolerant_sim_dyad(dir);
  const fs::path protocol =
      dir.write("p.lua",
                "protocol{ name = 'interrupted' }\n"
                "trial{ name = 'soft', duration = 60, coupling = joint{ K = 30, C = 4 } }\n"
                "trial{ name = 'never', duration = 1 }\n");
  Child run(dir, {"run", protocol.string(), "--hw", hw.string(), "--out", session.string()});
  test::wait_for_trial_start(session);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // K ramping in
  for (int i = 0; i < signals; ++i) {
    run.signal(SIGINT);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  Interrupted r;
  r.status = run.wait();
  r.out = run.out();
  r.err = run.err();
  r.events = read_events(session);
  r.session = log::read_session_json(session / "session.json");
  r.trial = read_trial(session / log::trial_file_name(1, "soft"));
  return r;
}

TEST(RunCli, CtrlCOfARealTimeRunRampsOutAndClosesTheSession) {
  const Interrupted r = interrupt_real_time_run(1);
  EXPECT_EQ(r.status, 130) << r.err;
  EXPECT_NE(r.out.find("session closed: "), std::string::npos) << r.out;
  // The loop's timing, with the lateness, in the run's last lines and in session.json.
  const std::regex timing_line(
      "\nloop timing: real time, [0-9]+ ticks of 3 ms; start lateness p50 [^;]+, p99 [^;]+, "
      "p99.9 [^;]+, max [^;]+; tick time p50 [^;]+, p99 [^;]+, max [^;]+; [0-9]+ overruns, "
      "[0-9]+ skipped periods; SCHED_(FIFO [0-9]+|OTHER), memory (not )?locked\nsession "
      "closed: ");
  EXPECT_TRUE(std::regex_search(r.out, timing_line)) << r.out;
  ASSERT_TRUE(r.session.loop_timing);
  EXPECT_FALSE(r.session.loop_timing->stepped);
  EXPECT_TRUE(r.session.loop_timing->lateness);
  EXPECT_TRUE(r.session.end.closed);
  ASSERT_EQ(r.session.trials.size(), 1u);  // 'never' did not begin
  EXPECT_TRUE(r.session.trials[0].ended);
  EXPECT_EQ(of_kind(r.events, log::EventKind::TrialEnd).size(), 1u);
  EXPECT_TRUE(of_kind(r.events, log::EventKind::Fault).empty());
  ASSERT_FALSE(r.trial.rows.empty());
  EXPECT_EQ(r.trial.rows.size() % 2, 0u);
  EXPECT_EQ(r.trial.number(r.trial.rows.size() - 1, "coupling_k_hip_l"), 0.0)
      << "the coupling ramped out before the trial ended";
}

// Before real exos, run checks as check does: also on the simulated dyad, where a callback sees
// a walking user's angles (the virtual clock's are 0). Refused there: exit 3, nothing created, no
// bus touched (vcan-dyad.lua's interfaces do not exist on this kernel: reaching them is exit 1).
TEST(RunCli, OnRealExosTheChecksIncludeTheSimulatedRun) {
  test::enter_source_dir();
  TempDir dir;
  const fs::path session = dir.path() / "session";
  const fs::path protocol =
      dir.write("walking.lua",
                "trial{ name = 'soft', duration = 5, coupling = joint{ K = 30, C = 4 },\n"
                "  each = function(st)\n"
                "    if st.A.angles_deg.hip_left ~= 0 then error('only when walking') end\n"
                "  end }\n");
  Child run(dir, {"run", protocol.string(), "--hw", "hw/vcan-dyad.lua", "--yes", "--out",
                  session.string()});
  EXPECT_EQ(run.wait(), 3) << run.out() << run.err();
  EXPECT_NE(run.err().find("walking.lua:3: only when walking"), std::string::npos) << run.err();
  EXPECT_NE(run.err().find("nothing was started"), std::string::npos) << run.err();
  EXPECT_FALSE(fs::exists(session));
}

// Torque on real exos is a prompt on the terminal that --yes does not answer: without a
// terminal the run is refused after the checks, before any folder, lock or bus exists (the
// interfaces of vcan-dyad.lua do not exist on this kernel: reaching them would be exit 1).
TEST(RunCli, RealExosWithoutATerminalAreRefusedUnlessUnattendedIsGiven) {
  test::enter_source_dir();
  TempDir dir;
  const fs::path session = dir.path() / "session";
  Child run(dir, {"run", "protocols/conditions/soft.lua", "--hw", "hw/vcan-dyad.lua", "--yes",
                  "--no-display", "--out", session.string()});
  EXPECT_EQ(run.wait(), 2) << run.out() << run.err();
  EXPECT_NE(run.err().find("describes real exos: torque is enabled at a prompt on the terminal, "
                           "and stdin is not one (--yes does not answer it); "
                           "--enable-torque-unattended enables it without"),
            std::string::npos)
      << run.err();
  EXPECT_FALSE(fs::exists(session));
  // With the option the run goes on to its next check: these exos have no calibration (6).
  Child unattended(dir,
                   {"run", "protocols/conditions/soft.lua", "--hw", "hw/vcan-dyad.lua", "--yes",
                    "--no-display", "--enable-torque-unattended", "--out", session.string()});
  EXPECT_EQ(unattended.wait(), 6) << unattended.out() << unattended.err();
  EXPECT_NE(unattended.err().find("no calibration of these exos"), std::string::npos)
      << unattended.err();
  EXPECT_EQ(unattended.err().find("stdin is not one"), std::string::npos) << unattended.err();
}

TEST(RunCli, AnOrderlyEndOfARealTimeRunIsNoSafetyReaction) {
  const Interrupted r = interrupt_real_time_run(1);
  EXPECT_EQ(r.status, 130) << r.err;
  for (const log::Event* e : of_kind(r.events, log::EventKind::SafetyReaction))
    ADD_FAILURE() << "safety reaction in a clean interrupt: " << e->text;
  bool session_end = false;
  for (const log::Event& e : r.events)
    session_end = session_end || std::string(e.text).rfind("session end: coupling ramped", 0) == 0;
  EXPECT_TRUE(session_end);
}

TEST(RunCli, ASecondCtrlCSafeStopsBothExosAndStillLeavesAValidLog) {
  const Interrupted r = interrupt_real_time_run(2);
  EXPECT_EQ(r.status, 130) << r.err;
  EXPECT_TRUE(r.session.end.closed);
  // The safe stop is the supervisor's reaction, logged as such.
  EXPECT_FALSE(of_kind(r.events, log::EventKind::SafetyReaction).empty());
  EXPECT_EQ(r.trial.rows.size() % 2, 0u);
}

// A protocol whose callback is stuck where the sandbox cannot stop it (a loop of pattern
// matches, each within the sandbox's bound, each long in C), on the real run only (the dry
// run's angles are 0). The loop ends the trial at its planned end regardless, and a SIGTERM still
// ends the run: the watchdog ramps out, closes the session without the script thread, exit 130.
constexpr const char* kStuckProtocol =
    "protocol{ name = 'stuck' }\n"
    "local s = string.rep('a', 999)\n"
    "trial{ name = 'hard', duration = 1, coupling = joint{ K = 70, C = 10 }, every = 0.1,\n"
    "  each = function(st)\n"
    "    if st.A.angles_deg.hip_left ~= 0 then\n"
    "      while true do string.find(s, '.-.-b') end\n"
    "    end\n"
    "  end }\n";

TEST(RunCli, AStuckProtocolCannotKeepTheCouplingOnAndSigtermStillEndsTheRun) {
  test::enter_source_dir();
  TempDir dir;
  const fs::path session = dir.path() / "session";
  const fs::path hw =
      dir.write("hw.lua", "return { supervisor = { max_overruns = 31, overrun_window = 0.1 } }\n");
  const fs::path protocol = dir.write("stuck.lua", kStuckProtocol);
  Child run(dir, {"run", protocol.string(), "--hw", hw.string(), "--out", session.string()});
  // The trial ends by the loop's own clock although its callback never returns.
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (slurp(session / "events.csv").find(",trial_end,") == std::string::npos &&
         std::chrono::steady_clock::now() < until && !run.exited())
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_NE(slurp(session / "events.csv").find(",trial_end,"), std::string::npos)
      << run.out() << run.err();
  run.signal(SIGTERM);
  const int status = run.wait_at_most(std::chrono::seconds(30));
  EXPECT_EQ(status, 130) << run.err();
  EXPECT_NE(run.err().find("has not come back"), std::string::npos) << run.err();
  const log::SessionFile s = log::read_session_json(session / "session.json");
  EXPECT_TRUE(s.end.closed);
  ASSERT_EQ(s.trials.size(), 1u);
  EXPECT_TRUE(s.trials[0].ended);
  const std::vector<log::Event> events = read_events(session);
  const auto starts = of_kind(events, log::EventKind::TrialStart);
  const auto ends = of_kind(events, log::EventKind::TrialEnd);
  ASSERT_EQ(starts.size(), 1u);
  ASSERT_EQ(ends.size(), 1u);
  EXPECT_LT(ends[0]->time - starts[0]->time, 1.0 + 3.0);  // planned 1 s, then the ramp-out
  EXPECT_TRUE(of_kind(events, log::EventKind::Fault).empty());
  bool abandoned = false;
  for (const log::Event& e : events)
    abandoned = abandoned || std::string(e.text).rfind("session abandoned: ", 0) == 0;
  EXPECT_TRUE(abandoned);
  const TrialCsv trial = read_trial(session / log::trial_file_name(1, "hard"));
  ASSERT_FALSE(trial.rows.empty());
  EXPECT_EQ(trial.number(trial.rows.size() - 1, "coupling_k_hip_l"), 0.0);
}

// On the stepped clock nothing ticks while the script is stuck; two Ctrl-C end it at once.
TEST(RunCli, TwoCtrlCEndAStuckFastRunAtOnce) {
  test::enter_source_dir();
  TempDir dir;
  const fs::path session = dir.path() / "session";
  const fs::path protocol = dir.write("stuck.lua", kStuckProtocol);
  Child run(dir, {"run", protocol.string(), "--fast", "--out", session.string()});
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (run.out().find("checks passed") == std::string::npos &&
         std::chrono::steady_clock::now() < until && !run.exited())
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  std::this_thread::sleep_for(std::chrono::seconds(1));  // into the trial's callback
  run.signal(SIGINT);
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));  // past the watchdog's grace
  run.signal(SIGINT);
  const int status = run.wait_at_most(std::chrono::seconds(30));
  EXPECT_EQ(status, 130) << run.err();
  EXPECT_TRUE(log::read_session_json(session / "session.json").end.closed);
}

}  // namespace
}  // namespace exodyad::script
