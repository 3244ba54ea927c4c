// `exodyad sim` without CAN: --help, usage errors (exit 2) and a bus that cannot be opened
// (exit 1, naming the interface). Running it on vcan against a master in another process is the
// vcan stage's test.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace {

using ::testing::HasSubstr;

struct Outcome {
  int status = -1;
  std::string out;  // stdout and stderr
};

// `exodyad <command> <args>`, stdout and stderr together.
Outcome command(const std::string& name, const std::string& args) {
  const std::string cmd =
      std::string(EXODYAD_BINARY_DIR "/src/cli/exodyad ") + name + " " + args + " 2>&1";
  Outcome r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p)) r.out += buf.data();
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

Outcome run(const std::string& args) { return command("sim", args); }

TEST(SimCli, HelpExitsZero) {
  const Outcome r = run("--help");
  EXPECT_EQ(r.status, 0);
  EXPECT_THAT(r.out, HasSubstr("usage: exodyad sim --bus-a IF --bus-b IF"));
}

TEST(SimCli, UsageErrorsExitTwo) {
  struct Case {
    const char* args;
    const char* message;
  };
  const Case cases[] = {
      {"", "--bus-a and --bus-b are required"},
      {"--bus-a vcan0", "--bus-a and --bus-b are required"},
      {"--bus-a vcan0 --bus-b vcan0", "--bus-a and --bus-b must differ"},
      {"--bus-a vcan0 --bus-b vcan1 --seed -3", "--seed: not a non-negative integer: '-3'"},
      {"--bus-a vcan0 --bus-b vcan1 --duration 0", "--duration: must be a number of seconds > 0"},
      {"--bus-a vcan0 --bus-b vcan1 --period 1000", "--period: must be 0.5..100 ms"},
      {"--bus-a vcan0 --bus-b vcan1 --imu-bus-a vcan1", "must not be the other exo's bus"},
      {"--bus-a vcan0 --bus-b vcan1 --frobnicate", "unknown option '--frobnicate'"},
      {"--bus-a vcan0 --bus-b vcan1 extra", "unexpected argument 'extra'"},
      {"--bus-a", "option --bus-a needs an argument"},
      {"--bus-a vcan0 --bus-b vcan1 --abort-connection-option 4",
       "--abort-connection-option: must be 0, 1, 2 or 3, got '4'"},
      {"--bus-a vcan0 --bus-b vcan1 --abort-connection-option 1.5",
       "--abort-connection-option: must be 0, 1, 2 or 3, got '1.5'"},
      {"--bus-a vcan0 --bus-b vcan1 --supported-modes 0",
       "--supported-modes: must be a nonzero 32-bit mask (e.g. 0x1ED), got '0'"},
      {"--bus-a vcan0 --bus-b vcan1 --supported-modes 0x100000000",
       "--supported-modes: must be a nonzero 32-bit mask (e.g. 0x1ED), got '0x100000000'"},
  };
  for (const Case& c : cases) {
    const Outcome r = run(c.args);
    EXPECT_EQ(r.status, 2) << c.args;
    EXPECT_THAT(r.out, HasSubstr(c.message)) << c.args;
  }
}

// The drive firmware options parse (the bus is what fails); what they do is the vcan stage's.
TEST(SimCli, DriveFirmwareOptionsAreAccepted) {
  const Outcome r =
      run("--bus-a exodyad-no-such0 --bus-b exodyad-no-such1 --supported-modes 0x1ED "
          "--abort-connection-option 0 --abort-connection-fixed");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_THAT(r.out, HasSubstr("exodyad-no-such0"));
}

TEST(SimCli, AMissingInterfaceExitsOneAndNamesIt) {
  const Outcome r = run("--bus-a exodyad-no-such0 --bus-b exodyad-no-such1 --duration 1");
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.out, HasSubstr("exodyad-no-such0"));
}

// exodyad probe on the built-in simulated dyad (its nodes in their factory state): exit 5, the
// differences the factory state has from what run writes, one exo only when asked.
Outcome probe(const std::string& args) { return command("probe", args); }

TEST(ProbeCli, TheFactoryStateDiffersAndTheExitStatusSaysSo) {
  const Outcome r = probe("--exo A --listen 0.1");
  EXPECT_EQ(r.status, 5) << r.out;
  EXPECT_THAT(r.out, HasSubstr("exo A on simulated: reached"));
  EXPECT_THAT(r.out, HasSubstr("0x1017:00 producer heartbeat time"));
  EXPECT_THAT(r.out, HasSubstr("differs, run writes it"));
  EXPECT_THAT(r.out, HasSubstr("summary exo A:"));
  EXPECT_EQ(r.out.find("exo B"), std::string::npos) << r.out;
  const Outcome j = probe("--exo B --listen 0.1 --json");
  EXPECT_EQ(j.status, 5);
  EXPECT_EQ(j.out.rfind("{\"exos\": [{\"exo\": \"B\"", 0), 0u) << j.out.substr(0, 200);
  EXPECT_THAT(j.out, HasSubstr("\"verdict\": \"differs\", \"run_writes\": true"));
}

TEST(ProbeCli, UsageErrorsExitTwo) {
  EXPECT_EQ(probe("--exo C").status, 2);
  EXPECT_EQ(probe("--listen 0").status, 2);
  EXPECT_EQ(probe("extra").status, 2);
  EXPECT_EQ(probe("--hw /nonexistent.lua").status, 3);
}

}  // namespace
