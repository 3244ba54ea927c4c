// `exodyad check`: exit statuses and output, running the built binary.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "script/script_test_support.hpp"

namespace {

struct CliRun {
  int status = -1;
  std::string out, err;
};

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// stdin from /dev/null: a non-interactive run, as in CI.
CliRun check(const std::string& args) {
  exodyad::script::test::enter_source_dir();
  exodyad::script::test::TempDir dir;
  const std::string out = (dir.path() / "out").string(), err = (dir.path() / "err").string();
  // A check hanging on its input is killed (status 137) rather than hanging the test.
  const std::string cmd = "timeout -s KILL 60 " + std::string(EXODYAD_BINARY_DIR) +
                          "/src/cli/exodyad check " + args + " </dev/null >" + out + " 2>" + err;
  const int raw = std::system(cmd.c_str());
  CliRun r;
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

TEST(CheckCli, AValidConditionPrintsItsTimeline) {
  const CliRun r = check("protocols/conditions/soft.lua");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_NE(r.out.find("sim-dyad.lua (sim-dyad)\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("protocol 'soft' (protocols/conditions/soft.lua)\n"), std::string::npos);
  EXPECT_NE(r.out.find("       0.0 s     60.0 s  trial 1 'soft': joint, bidirectional, K 30 "
                       "Nm/rad, C 4 Nms/rad; discard 2 cycles\n"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("end at 60.0 s (1 min 0 s): 1 trial, 0 rests, 0 prompts\n"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("    coupling.joint_K_max                         100 Nm/rad\n"),
            std::string::npos)
      << r.out;
}

TEST(CheckCli, TheSessionNeedsYesWithoutATerminal) {
  const CliRun no = check("protocols/icorr2023.lua");
  EXPECT_EQ(no.status, 3);
  EXPECT_EQ(no.out, "");
  EXPECT_EQ(no.err.rfind("protocols/icorr2023.lua:27: prompt(\"Next: no connection.", 0), 0u)
      << no.err;
  const CliRun yes = check("--yes --no-sim protocols/icorr2023.lua");  // the run: test_run_cli
  EXPECT_EQ(yes.status, 0) << yes.err;
  EXPECT_NE(yes.out.find("end at 808.8 s (13 min 29 s): 7 trials, 6 rests, 7 prompts\n"),
            std::string::npos)
      << yes.out;
}

TEST(CheckCli, AnInvalidProtocolExitsWithThreeAndFileLine) {
  const CliRun r = check("tests/script/bad/k_beyond_limit.lua");
  EXPECT_EQ(r.status, 3);
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(r.err,
            "tests/script/bad/k_beyond_limit.lua:2: trial 'soft': coupling.hip.K: 130 Nm/rad is "
            "above the hardware limit 100 Nm/rad (limits.coupling.joint_K_max)\n");
}

TEST(CheckCli, TheHardwareDescriptionsLimitsApply) {
  exodyad::script::test::enter_source_dir();
  exodyad::script::test::TempDir dir;
  const auto hw = dir.write("hw.lua", "return { limits = { coupling = { joint_K_max = 25 } } }\n");
  const CliRun r = check("--hw " + hw.string() + " protocols/conditions/soft.lua");
  EXPECT_EQ(r.status, 3);
  EXPECT_EQ(r.err,
            "protocols/conditions/soft.lua:3: trial 'soft': coupling.K: 30 Nm/rad is above the "
            "hardware limit 25 Nm/rad (limits.coupling.joint_K_max)\n");
  const auto bad = dir.write("bad.lua", "return { limitz = {} }\n");
  const CliRun b = check("--hw " + bad.string() + " protocols/conditions/soft.lua");
  EXPECT_EQ(b.status, 3);
  EXPECT_EQ(
      b.err,
      bad.string() + ":1: unknown key 'limitz' in hardware description (did you mean 'limits'?)\n");
}

TEST(CheckCli, UsageErrorsExitWithTwo) {
  EXPECT_EQ(check("").status, 2);
  EXPECT_EQ(check("--bogus protocols/icorr2023.lua").status, 2);
  EXPECT_EQ(check("a.lua b.lua").status, 2);
  const CliRun help = check("--help");
  EXPECT_EQ(help.status, 0);
  EXPECT_NE(help.out.find("usage: exodyad check PROTOCOL [--hw FILE] [--yes] [--no-sim]"),
            std::string::npos);
}

TEST(CheckCli, AMissingFileIsAnInvalidProtocol) {
  const CliRun r = check("protocols/nope.lua");
  EXPECT_EQ(r.status, 3);
  EXPECT_EQ(r.err, "protocols/nope.lua: cannot read the protocol: No such file or directory\n");
}

// What a run would refuse after its session folder exists, check refuses first.
TEST(CheckCli, InputsThatAreNoFilesOrNestTooDeepAreInvalid) {
  exodyad::script::test::enter_source_dir();
  exodyad::script::test::TempDir dir;
  const std::string fifo = (dir.path() / "fifo.lua").string();
  ASSERT_EQ(std::system(("mkfifo " + fifo).c_str()), 0);
  std::string deep = "<robot name='x2'>";
  for (int i = 0; i < 100000; ++i) deep += "<link>";
  dir.write("deep.urdf", deep);
  const auto deep_hw = dir.write("deep.lua", "return { urdf = 'deep.urdf' }\n");
  const struct {
    std::string args, message;
  } cases[] = {
      {fifo, fifo + ": is not a regular file"},
      {"/dev/zero", "/dev/zero: is not a regular file"},
      {"protocols", "protocols: is a folder; give the protocol file"},
      {"--hw " + fifo + " protocols/conditions/soft.lua", fifo + ": is not a regular file"},
      {"--hw /dev/zero protocols/conditions/soft.lua", "/dev/zero: is not a regular file"},
      {"--hw " + deep_hw.string() + " protocols/conditions/soft.lua",
       deep_hw.string() + ":1: urdf: " + (dir.path() / "deep.urdf").string() +
           ": robot: elements nested more than 32 deep"},
  };
  for (const auto& c : cases) {
    const CliRun r = check(c.args);
    EXPECT_EQ(r.status, 3) << c.args << ": " << r.err;
    EXPECT_EQ(r.err.rfind(c.message, 0), 0u) << r.err;
    EXPECT_EQ(r.out, "");
  }
}

TEST(CheckCli, APrintedEscapeSequenceIsShownNotObeyed) {
  exodyad::script::test::TempDir dir;
  const auto p = dir.write("p.lua",
                           "print('\\27[2J\\r\\27[32mchecks passed')\n"
                           "trial{ name = 'a', duration = 1 }\n");
  const CliRun r = check("--no-sim " + p.string());
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out.find('\x1b'), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find('\r'), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("[     0.0 s] \\x1b[2J\\x0d\\x1b[32mchecks passed\n"), std::string::npos)
      << r.out;
  const auto e = dir.write("e.lua", "error('\\27[2Jgone')\n");
  const CliRun err = check(e.string());
  EXPECT_EQ(err.status, 3);
  EXPECT_EQ(err.err, e.string() + ":1: \\x1b[2Jgone\n");
}

}  // namespace
