// `exodyad run` and what it shares with other processes, running the built binary: a session
// folder another run writes, a bus another run is the master of, a disk that fills up during the
// run, and a reader of its output that goes away (`| head -1`).
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "cli/run_child.hpp"
#include "hardware/calibration.hpp"
#include "host/engine_host.hpp"
#include "host/session_test_support.hpp"
#include "log/csv.hpp"
#include "log/event.hpp"
#include "log/lock_file.hpp"
#include "log/session_info.hpp"
#include "script/script_test_support.hpp"

namespace exodyad::script {
namespace {

namespace fs = std::filesystem;
using test::Child;
using test::of_kind;
using test::read_events;
using test::slurp;
using test::TempDir;

std::set<std::string> names_in(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  return names;
}

// Every line of a CSV ends in '\n' and the ticks of each exo only grow: one writer wrote it.
void expect_one_writer(const fs::path& csv) {
  const std::string text = slurp(csv);
  ASSERT_FALSE(text.empty()) << csv;
  EXPECT_EQ(text.back(), '\n') << csv;
  const test::TrialCsv t = test::read_trial(csv);
  long long last[2] = {-1, -1};
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    const int exo = t.rows[i][t.column("exo")] == "A" ? 0 : 1;
    const long long tick = std::stoll(t.rows[i][t.column("tick")]);
    ASSERT_GT(tick, last[exo]) << csv << " row " << i + 1;
    last[exo] = tick;
  }
}

TEST(RunCliShared, ASecondRunOnAFolderInUseIsRefusedAndTheFirstGoesOn) {
  test::enter_source_dir();
  TempDir dir;
  const fs::path session = dir.path() / "session";
  const fs::path hw = test::tolerant_sim_dyad(dir);
  const fs::path protocol =
      dir.write("p.lua",
                "protocol{ name = 'shared' }\n"
                "trial{ name = 'long', duration = 60, coupling = joint{ K = 30, C = 4 } }\n");
  Child first(dir, {"run", protocol.string(), "--hw", hw.string(), "--no-display", "--out",
                    session.string()});
  ASSERT_TRUE(test::wait_for_trial_start(session)) << first.err();
  const std::set<std::string> before = names_in(session);
  EXPECT_TRUE(before.count("session.lock"));

  TempDir other;
  Child second(other, {"run", protocol.string(), "--fast", "--yes", "--out", session.string()});
  EXPECT_EQ(second.wait(), 1);
  EXPECT_NE(second.err().find("exodyad run: " + session.string() +
                              ": in use by another exodyad run (pid " +
                              std::to_string(first.pid()) + "); choose another folder"),
            std::string::npos)
      << second.err();
  EXPECT_EQ(names_in(session), before);

  first.signal(SIGINT);
  EXPECT_EQ(first.wait(), 130) << first.err();
  const log::SessionFile s = log::read_session_json(session / "session.json");
  EXPECT_TRUE(s.end.closed);
  EXPECT_EQ(s.info.protocol_path, protocol.string());
  ASSERT_EQ(s.trials.size(), 1u);
  expect_one_writer(session / s.trials[0].file);
  EXPECT_EQ(of_kind(read_events(session), log::EventKind::TrialStart).size(), 1u);
  EXPECT_FALSE(fs::exists(session / "session.lock"));
}

TEST(RunCliShared, ABusAnotherProcessIsTheMasterOfIsRefusedBeforeAnythingExists) {
  test::enter_source_dir();
  TempDir dir;
  const fs::path session = dir.path() / "session";
  // The vcan description with buses of this test's own.
  const std::string bus = "xr" + std::to_string(::getpid());
  std::string text = slurp("hw/vcan-dyad.lua");
  text.replace(text.find("\"vcan0\""), 7, "'" + bus + "'");
  text.replace(text.find("\"vcan1\""), 7, "'x" + bus + "'");
  const fs::path hw = dir.write("real.lua", text);
  // A calibration of these exos made now: run refuses real exos without one.
  script::Calibration c;
  const std::time_t now = std::time(nullptr);
  for (script::ExoCalibration& e : c.exo) {
    e.strain_offset_raw = {1500, 1500, 1500, 1500};
    e.pitch_offset = 0;
    e.offset_counts = std::array<std::int32_t, 4>{};
    e.made = {now, now, now};
  }
  script::write_calibration(c, script::load_hardware(hw).dyad, script::calibration_path(hw));
  // This test process stands for the other master.
  log::LockFile::Attempt held = log::LockFile::try_acquire(bus_lock_path(bus));
  ASSERT_TRUE(held.lock) << held.error;
  Child run(dir, {"run", "protocols/conditions/soft.lua", "--yes", "--no-display",
                  "--enable-torque-unattended", "--hw", hw.string(), "--out", session.string()});
  EXPECT_EQ(run.wait(), 1);
  EXPECT_EQ(run.err(), "exodyad run: CAN interface '" + bus +
                           "' is in use by another exodyad run (pid " + std::to_string(::getpid()) +
                           "): one master per bus (" + bus_lock_path(bus).string() + ")\n");
  EXPECT_FALSE(fs::exists(session));
  EXPECT_FALSE(fs::exists(bus_lock_path("x" + bus))) << "the refused run keeps no lock";
}

// A disk that fills up during the trial (a tmpfs of 2 MiB: 4 s of rows): the run stops with
// exit status 1 and leaves a valid folder that says why.
TEST(RunCliShared, AFullDiskStopsTheRunAndTheFolderSaysWhy) {
  test::enter_source_dir();
  log::testing::SmallDisk disk(2 << 20);
  if (!disk.skip_reason().empty()) GTEST_SKIP() << disk.skip_reason();
  TempDir dir;
  const fs::path session = disk.path() / "session";
  const fs::path protocol =
      dir.write("p.lua",
                "protocol{ name = 'full' }\n"
                "trial{ name = 'long', duration = 60, coupling = joint{ K = 30, C = 4 } }\n");
  Child run(dir, {"run", protocol.string(), "--fast", "--yes", "--out", session.string()});
  EXPECT_EQ(run.wait(), 1) << run.err();
  const std::string csv = (session / "trial_01_long.csv").string();
  EXPECT_NE(run.err().find("exodyad run: the session log failed: " + csv +
                           ": write: No space left on device"),
            std::string::npos)
      << run.err();
  const log::SessionFile s = log::read_session_json(session / "session.json");
  EXPECT_TRUE(s.end.closed);
  EXPECT_EQ(s.end.failure, csv + ": write: No space left on device");
  const std::vector<log::Event> ev = read_events(session);
  EXPECT_EQ(of_kind(ev, log::EventKind::TrialStart).size(), 1u);
  EXPECT_EQ(of_kind(ev, log::EventKind::TrialEnd).size(), 1u);
  ASSERT_FALSE(of_kind(ev, log::EventKind::Fault).empty());
  EXPECT_NE(std::string(of_kind(ev, log::EventKind::Fault)[0]->text).find("log"),
            std::string::npos);
  ASSERT_EQ(s.trials.size(), 1u);
  expect_one_writer(session / s.trials[0].file);
  EXPECT_EQ(test::read_trial(session / s.trials[0].file).rows.size(), s.trials[0].rows);
  // Start-up's rows (before the trial) in idle.csv; no temporary file, no lock left.
  EXPECT_EQ(names_in(session),
            (std::set<std::string>{"events.csv", "idle.csv", "session.json", "trial_01_long.csv"}));
}

// `exodyad run ... | head -1`: the reader goes after the first line; the run goes on to its end
// and closes the session as if its output were read.
TEST(RunCliShared, AReaderThatGoesAwayDoesNotEndTheRun) {
  test::enter_source_dir();
  TempDir dir;
  const fs::path session = dir.path() / "session";
  const fs::path protocol =
      dir.write("p.lua",
                "protocol{ name = 'piped' }\n"
                "trial{ name = 'a', duration = 2, coupling = joint{ K = 30, C = 4 } }\n"
                "print('between the trials')\n"
                "trial{ name = 'b', duration = 2 }\n");
  Child run(dir, {"run", protocol.string(), "--fast", "--yes", "--out", session.string()},
            Child::Stdout::kPipe);
  EXPECT_EQ(run.read_first_line_and_close(), "session: " + session.string() + "\n");
  EXPECT_EQ(run.wait(), 0) << run.err();
  const log::SessionFile s = log::read_session_json(session / "session.json");
  EXPECT_TRUE(s.end.closed);
  EXPECT_EQ(s.end.failure, "");
  ASSERT_EQ(s.trials.size(), 2u);
  EXPECT_TRUE(s.trials[1].ended);
}

}  // namespace
}  // namespace exodyad::script
