// Commissioning across processes over vcan: `exodyad sim` plays both X2s in their factory state
// (or with the drive firmware its options set) in one process, and `exodyad probe` or
// `exodyad run` talks to them from another, as it would to two real X2s.
//  - probe of the factory state against hw/vcan-dyad.lua: the table, and the differences the
//    factory state has from the description (exit 5);
//  - a short hard-coupled trial in profile torque with the drives' factory PDO mapping kept, at
//    333 Hz, completes;
//  - the drives' 0x6007 written by the start-up: a SIGKILL of the engine leaves every drive to
//    stop by its own reaction, the one the start-up wrote (disable voltage), not the one it
//    powered on with (no action);
//  - drives whose 0x6007 stays 0 (no action): probe reports it, start-up refuses; drives without
//    cyclic synchronous torque asked for it: start-up refuses, naming 0x6502.
// No timing is asserted: the guest is emulated.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "vcan/child_process.hpp"
#include "vcan/lab_on_vcan.hpp"

namespace exodyad::vcan_test {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

const char* const kJoints[] = {"left hip", "left knee", "right hip", "right knee"};

fs::path scratch(const std::string& name) {
  const fs::path d = fs::path(::testing::TempDir()) /
                     ("exodyad-vcan-commissioning-" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

void write_file(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

std::string trial(int seconds) {
  return "trial{ name = \"hard\", description = \"hard joint coupling\", duration = " +
         std::to_string(seconds) + ", coupling = joint{ K = 70, C = 10 } }\n";
}

class Commissioning : public ::testing::Test {
 protected:
  void SetUp() override {
    EXODYAD_REQUIRE_VCAN("vcan0");
    EXODYAD_REQUIRE_VCAN("vcan1");
  }
  // `exodyad sim` on vcan0 / vcan1 with these extra options, until it is ready.
  void start_sim(std::vector<std::string> options) {
    std::vector<std::string> argv = {exodyad_binary(), "sim",     "--bus-a",
                                     "vcan0",          "--bus-b", "vcan1"};
    argv.insert(argv.end(), options.begin(), options.end());
    sim = std::make_unique<ChildProcess>(argv, false, ChildProcess::Stderr::ToStdout);
    ASSERT_TRUE(sim->wait_for_output("exodyad sim: ready", 60s)) << sim->output();
  }
  void TearDown() override {
    if (!sim) return;
    sim->signal(SIGTERM);
    const auto exit = sim->wait(30s);
    ASSERT_TRUE(exit.has_value());
    EXPECT_TRUE(exit->exited && exit->code == 0) << exit->describe() << "\n" << sim->output();
  }
  ExitInfo exodyad(std::vector<std::string> args, std::string& out, Seconds timeout = 240s) {
    args.insert(args.begin(), exodyad_binary());
    return run_command(args, &out, ChildProcess::Stderr::ToStdout, timeout);
  }
  // A run of `protocol` on `description`, in `dir`, as a bench test without a terminal starts
  // it (torque enabled unattended: nobody in the simulated exos).
  std::vector<std::string> run_args(const fs::path& dir, const std::string& description,
                                    const std::string& protocol) {
    write_file(dir / "hw.lua", description);
    write_file(dir / "protocol.lua", protocol);
    return {"run",   (dir / "protocol.lua").string(), "--hw",         (dir / "hw.lua").string(),
            "--yes", "--enable-torque-unattended",    "--no-display", "--quiet",
            "--out", (dir / "session").string()};
  }
  // The calibration every run on real exos needs, made against the simulated X2s.
  void calibrate(const fs::path& dir) {
    std::string out;
    const ExitInfo e = calibrate_on_vcan(dir / "hw.lua", out);
    ASSERT_TRUE(e.exited && e.code == 0) << e.describe() << "\n"
                                         << out << "\nsim:\n"
                                         << sim->output();
    ASSERT_TRUE(fs::exists(dir / "hw.calibration.lua")) << out;
  }
  static std::string drive(int exo, int joint) {
    return std::string("exodyad sim: exo ") + (exo == 0 ? "A" : "B") + ": drive " + kJoints[joint] +
           " (node " + std::to_string(joint + 1) + "): ";
  }

  std::unique_ptr<ChildProcess> sim;
};

TEST_F(Commissioning, ProbeOfTheFactoryStateShowsItsDifferencesFromTheDescription) {
  start_sim({});
  std::string out;
  const ExitInfo e = exodyad({"probe", "--hw", EXODYAD_SOURCE_DIR "/hw/vcan-dyad.lua"}, out);
  EXPECT_TRUE(e.exited && e.code == 5) << e.describe() << "\n" << out;
  EXPECT_THAT(out, HasSubstr("exo A on vcan0: reached"));
  EXPECT_THAT(out, HasSubstr("exo B on vcan1: reached"));
  for (const std::string& line : lines_of(out))
    if (line.rfind("exo ", 0) == 0 || line.rfind("summary", 0) == 0)
      std::printf("[ measured ] probe: %s\n", line.c_str());
  // What the factory state is and the description (cst, compact layout) is not: no heartbeat,
  // no mode set, the drives' own PDOs. Every drive of both exos has its rows.
  EXPECT_THAT(out, HasSubstr("0x1017:00 producer heartbeat time"));
  EXPECT_THAT(out, HasSubstr("0x6061:00 modes of operation display"));
  EXPECT_THAT(out, HasSubstr("0x6007:00 abort connection option code"));
  EXPECT_THAT(out, HasSubstr("differs"));
  EXPECT_THAT(out, HasSubstr("(run writes it)"));
  // Nothing was written, nothing moved: no drive left its power-on state.
  EXPECT_THAT(sim->output(), Not(HasSubstr("-> switched on")));
}

// At the lab's 333 Hz on a kernel with vcan. In scripts/vcan-test's emulated guest
// (EXODYAD_VCAN_GUEST) at 100 Hz: there both processes, eight drives and their sensor nodes share
// two emulated CPUs, and at 333 Hz the strain-gauge PDOs arrived too late for the zeroing's
// 4 s (seen on a host at load 10); what the guest tests is the layout across processes.
// This run is what found the kinematic filter's chain of impulses (one late sample froze the
// interaction estimate for up to 0.67 s, and strain_saturated stopped the trial): across
// processes the samples arrive with the jitter a stepped clock never has.
TEST_F(Commissioning, AHardCoupledTrialInProfileTorqueWithTheFactoryLayoutCompletes) {
  const bool emulated = std::getenv("EXODYAD_VCAN_GUEST") != nullptr;
  const int rate_hz = emulated ? 100 : 333;
  start_sim({"--period", emulated ? "10" : "3"});
  const fs::path dir = scratch("profile-torque");
  const std::string description = lab_on_vcan(
      "{ drive_mode = \"profile_torque\", pdo_layout = \"factory\", abort_connection_option = 1 }",
      rate_hz);
  std::vector<std::string> args = run_args(dir, description, trial(5));
  calibrate(dir);
  std::string out;
  const ExitInfo e = exodyad(args, out);
  std::ifstream events_file(dir / "session" / "events.csv");
  const std::string events{std::istreambuf_iterator<char>(events_file), {}};
  ASSERT_TRUE(e.exited && e.code == 0) << e.describe() << "\n"
                                       << out << "\nevents.csv:\n"
                                       << events << "\nsim:\n"
                                       << sim->output();
  std::ifstream session(dir / "session" / "session.json");
  const std::string json{std::istreambuf_iterator<char>(session), {}};
  EXPECT_THAT(json, HasSubstr("\"rate_hz\": " + std::to_string(rate_hz))) << json;
  // (what the simulator printed is read as it is waited for)
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 4; ++j)
      EXPECT_TRUE(sim->wait_for_output(drive(i, j) + "switched on -> operation enabled", 30s))
          << drive(i, j) << "\n"
          << sim->output();
  // The drives faulted by themselves between calibrate and run (their heartbeat consumer, as
  // the start-up set it, saw calibrate's master go) and run's start-up reset them; none since.
  const std::size_t enabled = sim->output().rfind("switched on -> operation enabled");
  EXPECT_THAT(sim->output().substr(enabled), Not(HasSubstr("-> fault")));
  std::printf("[ measured ] profile torque, factory layout, %d Hz, 5 s hard trial:\n%s\n", rate_hz,
              out.c_str());
}

TEST_F(Commissioning, SigkillOfTheEngineStopsEveryDriveByTheReactionTheStartUpWrote) {
  // The drives power on with 0x6007 = 0 (no action); the start-up writes 2 (disable voltage).
  // At 100 Hz: what is tested is the drives' own reaction, not the rate, and the emulated guest
  // keeps up with it on a busy host.
  start_sim({"--abort-connection-option", "0", "--period", "10"});
  const fs::path dir = scratch("sigkill");
  const std::string description = lab_on_vcan(
      "{ drive_mode = \"profile_torque\", pdo_layout = \"factory\", abort_connection_option = 2 }",
      100);
  std::vector<std::string> argv = run_args(dir, description, trial(30));
  calibrate(dir);
  argv.insert(argv.begin(), exodyad_binary());
  ChildProcess run(argv, false, ChildProcess::Stderr::ToStdout);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 4; ++j)
      ASSERT_TRUE(sim->wait_for_output(drive(i, j) + "switched on -> operation enabled", 280s))
          << drive(i, j) << "\nsim:\n"
          << sim->output() << "\nrun:\n"
          << run.output();
  const std::size_t from = sim->output().size();
  run.signal(SIGKILL);
  const auto exit = run.wait(10s);
  ASSERT_TRUE(exit.has_value());
  EXPECT_EQ(exit->signal, SIGKILL) << exit->describe();
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 4; ++j)
      EXPECT_TRUE(
          sim->wait_for_output(drive(i, j) + "operation enabled -> switch on disabled", 30s, from))
          << drive(i, j) << "\n"
          << sim->output().substr(from);
  EXPECT_THAT(sim->output().substr(from), Not(HasSubstr("-> fault")));
}

TEST_F(Commissioning, DrivesWhoseAbortOptionIsZeroAreReportedAndRefused) {
  start_sim({"--abort-connection-option", "0", "--abort-connection-fixed"});
  std::string out;
  ExitInfo e = exodyad({"probe", "--hw", EXODYAD_SOURCE_DIR "/hw/vcan-dyad.lua"}, out);
  EXPECT_TRUE(e.exited && e.code == 5) << e.describe() << "\n" << out;
  EXPECT_THAT(out, HasSubstr("0 (no action)"));

  // The description writes 1: the drive refuses the write. It keeps the drive's: start-up
  // refuses the 0 before writing anything. The start-up of the lab's first command on real exos,
  // calibrate (run refuses them uncalibrated before its start-up), is run's.
  const std::pair<const char*, const char*> cases[] = {
      {"1",
       "X2 'A': node 1 (drive, left hip): writing 1 to 0x6007:00 abort connection option "
       "code"},
      {"-1",
       "X2 'A': node 1 (drive, left hip): 0x6007 abort connection option code is 0 (no "
       "action)"}};
  for (const auto& [option, message] : cases) {
    const fs::path dir = scratch(std::string("abort-zero") + option);
    (void)run_args(dir,
                   lab_on_vcan("{ drive_mode = \"profile_torque\", pdo_layout = "
                               "\"factory\", abort_connection_option = " +
                               std::string(option) + " }"),
                   trial(5));
    e = calibrate_on_vcan(dir / "hw.lua", out);
    EXPECT_TRUE(e.exited && e.code == 1) << e.describe() << "\n" << out;
    EXPECT_THAT(out, HasSubstr(message));
    EXPECT_FALSE(fs::exists(dir / "hw.calibration.lua"));
  }
  EXPECT_THAT(sim->output(), Not(HasSubstr("-> switched on")));
}

TEST_F(Commissioning, CstOnDrivesWithoutMode10IsRefusedNamingTheObject) {
  start_sim({"--supported-modes", "0x1ED"});
  const fs::path dir = scratch("no-cst");
  std::string out;
  (void)run_args(dir, lab_on_vcan("{ drive_mode = \"cst\", pdo_layout = \"compact\" }"), trial(5));
  const ExitInfo e = calibrate_on_vcan(dir / "hw.lua", out);  // its start-up is run's
  EXPECT_TRUE(e.exited && e.code == 1) << e.describe() << "\n" << out;
  EXPECT_THAT(out, HasSubstr("X2 'A': node 1 (drive, left hip): 0x6502 supported drive modes "
                             "0x000001ED has no cyclic synchronous torque (10)"));
  EXPECT_THAT(sim->output(), Not(HasSubstr("-> switched on")));
}

}  // namespace
}  // namespace exodyad::vcan_test
