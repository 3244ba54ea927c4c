// `exodyad repl` driven as a user drives it: the built binary on a pseudo-terminal (forkpty),
// the simulated dyad on the real-time clock, lines typed and the output read until the next
// prompt appears (with a timeout, never a fixed sleep), then the session folder read back.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "script/script_test_support.hpp"

namespace {

using Clock = std::chrono::steady_clock;

std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, sep)) out.push_back(cell);
  return out;
}

// A CSV file as rows of named cells (no quoted commas in the columns read here).
std::vector<std::map<std::string, std::string>> read_csv(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = split(line, ',');
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    const std::vector<std::string> cells = split(line, ',');
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < header.size() && i < cells.size(); ++i) row[header[i]] = cells[i];
    rows.push_back(std::move(row));
  }
  return rows;
}

// The REPL on a pseudo-terminal.
class ReplOnPty {
 public:
  // exodyad repl, or exodyad run PROTOCOL --repl when `protocol` is given.
  ReplOnPty(const std::filesystem::path& out_dir, const std::filesystem::path& history,
            const std::filesystem::path& protocol = {}) {
    const std::string binary = std::string(EXODYAD_BINARY_DIR) + "/src/cli/exodyad";
    pid_ = forkpty(&master_, nullptr, nullptr, nullptr);
    if (pid_ == 0) {
      setenv("EXODYAD_HISTORY", history.c_str(), 1);
      if (protocol.empty())
        execl(binary.c_str(), "exodyad", "repl", "--out", out_dir.c_str(), "--seed", "7",
              static_cast<char*>(nullptr));
      else
        execl(binary.c_str(), "exodyad", "run", protocol.c_str(), "--repl", "--out",
              out_dir.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
  }
  ~ReplOnPty() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (master_ >= 0) close(master_);
  }
  bool started() const { return pid_ > 0 && master_ >= 0; }

  // Reads until `marker` appeared; returns what came before it (and consumes the marker). On a
  // timeout, fails the test and returns everything read.
  std::string read_until(const std::string& marker, double timeout = 30) {
    const auto end = Clock::now() + std::chrono::duration<double>(timeout);
    while (true) {
      if (const auto at = buffer_.find(marker); at != std::string::npos) {
        std::string before = buffer_.substr(0, at);
        buffer_.erase(0, at + marker.size());
        return before;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now());
      if (left.count() <= 0 || !fill(static_cast<int>(left.count()))) {
        ADD_FAILURE() << "no '" << marker << "' within " << timeout << " s; output:\n" << buffer_;
        std::string all = buffer_;
        buffer_.clear();
        return all;
      }
    }
  }
  // Types a line and returns the output up to the next main prompt.
  std::string type(const std::string& line, const std::string& prompt = "\n> ") {
    send(line + "\r");
    return read_until(prompt);
  }
  // Types `line` again (polling every 20 ms) until its output contains `needle`; the last output.
  std::string type_until(const std::string& line, const std::string& needle, double timeout = 30) {
    const auto end = Clock::now() + std::chrono::duration<double>(timeout);
    std::string out;
    while (Clock::now() < end) {
      out = type(line);
      if (out.find(needle) != std::string::npos) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));  // poll, not a timing
    }
    return out;
  }
  void send(const std::string& bytes) {
    ASSERT_EQ(write(master_, bytes.data(), bytes.size()), static_cast<ssize_t>(bytes.size()));
  }
  // Waits for the process to end, reading its last output; its exit status (-1: timeout).
  int wait_exit(std::string& rest, double timeout = 30) {
    const auto end = Clock::now() + std::chrono::duration<double>(timeout);
    while (Clock::now() < end) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        exited_ = true;
        while (fill(100)) {
        }
        rest = buffer_;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      (void)fill(100);
    }
    rest = buffer_;
    return -1;
  }

 private:
  bool fill(int ms) {
    pollfd p{master_, POLLIN, 0};
    if (poll(&p, 1, ms) <= 0) return true;  // nothing yet
    char buf[4096];
    const ssize_t n = read(master_, buf, sizeof buf);
    if (n <= 0) return false;  // EIO: the child closed the terminal
    buffer_.append(buf, static_cast<std::size_t>(n));
    return true;
  }

  pid_t pid_ = -1;
  int master_ = -1;
  bool exited_ = false;
  std::string buffer_;
};

// Types `state` (polling every 20 ms) until both users' lines show `applied`; the last output.
std::string wait_applied(ReplOnPty& repl, const std::string& applied) {
  std::string state;
  const auto give_up = Clock::now() + std::chrono::seconds(30);
  while (Clock::now() < give_up) {
    state = repl.type("state");
    const std::size_t b = state.find("\nB:");
    if (b != std::string::npos && state.find(applied) < b &&
        state.find(applied, b) != std::string::npos)
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // poll, not a timing
  }
  return state;
}

TEST(ReplOnTerminal, ChangeReadStateRefuseMultiLineExpressionAndQuit) {
  exodyad::script::test::enter_source_dir();
  exodyad::script::test::TempDir dir;
  const std::filesystem::path session = dir.path() / "session";
  const std::filesystem::path history = dir.path() / "history";
  ReplOnPty repl(session, history);
  ASSERT_TRUE(repl.started());
  const std::string banner = repl.read_until("\n> ", 60);
  EXPECT_NE(banner.find("simulated dyad, real time"), std::string::npos) << banner;

  // The change, as shown: 40 Nm/rad at the default 50 Nm/rad per s takes 0.8 s.
  EXPECT_NE(repl.type("set hip.K 40").find("hip.K 0 -> 40 Nm/rad (ramp 0.8 s)"), std::string::npos);
  // The live state until the ramp reached 40 on both hips of both users.
  const std::string state = wait_applied(repl, "applied K 40.0 0.0 40.0 0.0 Nm/rad");
  EXPECT_NE(state.find("torque enabled"), std::string::npos) << state;
  EXPECT_NE(state.find("faults none"), std::string::npos) << state;
  EXPECT_NE(state.find("\nA: "), std::string::npos) << state;
  EXPECT_NE(state.find("tau_int"), std::string::npos) << state;
  EXPECT_NE(state.find("applied K 40.0 0.0 40.0 0.0 Nm/rad", state.find("\nB:")), std::string::npos)
      << state;
  EXPECT_NE(repl.type("coupling").find("target: joint, bidirectional, K hip 40, knee 0 Nm/rad"),
            std::string::npos);

  // Refusals: the step rule (40 -> 100 is 150 %) and the hardware limit (100 Nm/rad).
  const std::string step = repl.type("set hip.K 100");
  EXPECT_NE(step.find("refused: hip.K 40 -> 100 Nm/rad is a step of 150 %"), std::string::npos)
      << step;
  const std::string limit = repl.type("set knee.K 120");
  EXPECT_NE(limit.find("refused:"), std::string::npos) << limit;
  EXPECT_NE(limit.find("above the hardware limit 100 Nm/rad"), std::string::npos) << limit;
  EXPECT_NE(repl.type("set hip.k 30").find("did you mean 'hip.K'?"), std::string::npos);

  // Lua: a multi-line chunk continues on '>>', a bare expression prints its value, an
  // assignment lives in the REPL's table, the Lua form of set.
  repl.send("for i = 1, 3 do\r");
  repl.read_until("\n>> ");
  repl.send("print(i * 10)\r");
  repl.read_until("\n>> ");
  const std::string loop = repl.type("end");
  EXPECT_NE(loop.find("10\r\n20\r\n30"), std::string::npos) << loop;
  EXPECT_NE(repl.type("2 + 3 * 4").find("\n14"), std::string::npos);
  repl.type("gain = 50");
  EXPECT_NE(repl.type("set(\"hip.K\", gain)").find("hip.K 40 -> 50 Nm/rad (ramp 0.2 s)"),
            std::string::npos);
  EXPECT_NE(repl.type("print = 1").find("cannot assign to 'print'"), std::string::npos);

  // Ctrl-C drops the unfinished chunk; the next line is a fresh one.
  repl.send("function f()\r");
  repl.read_until("\n>> ");
  repl.send("\x03");
  repl.read_until("\n> ");
  EXPECT_NE(repl.type("f").find("undefined name 'f'"), std::string::npos);

  // Ctrl-C while a command runs stops that command (the sandbox's hook), not the session.
  repl.send("print('busy') local n = 0 for i = 1, 5000000 do n = n + #tostring(state()) end\r");
  repl.read_until("busy\r\n");
  repl.send("\x03");
  const std::string stopped = repl.read_until("\n> ");
  EXPECT_NE(stopped.find("interrupted (Ctrl-C)"), std::string::npos) << stopped;
  EXPECT_NE(repl.type("1 + 1").find("\n2"), std::string::npos);

  // Tab completes a key ("left.kn" -> "left.knee.", the common part of its three keys).
  EXPECT_NE(repl.type("set left.kn\tK 10").find("left.knee.K 0 -> 10 Nm/rad"), std::string::npos);

  repl.send("quit\r");
  std::string rest;
  EXPECT_EQ(repl.wait_exit(rest), 0) << rest;
  EXPECT_NE(rest.find("session complete"), std::string::npos) << rest;

  // events.csv: every changed value with source repl and its time, the shown lines, the
  // refusals; the rows (idle.csv, no trial open) show the ramp.
  const auto events = read_csv(session / "events.csv");
  double t_set = -1, t_refused = -1, t_second = -1;
  for (const auto& e : events) {
    if (e.at("kind") == "param_change" && e.at("key") == "coupling.joint.k.hip_l") {
      EXPECT_EQ(e.at("source"), e.at("new_value") == "0" ? "operator" : "repl");
      if (e.at("old_value") == "0" && e.at("new_value") == "40") t_set = std::stod(e.at("time"));
      if (e.at("old_value") == "40" && e.at("new_value") == "50")
        t_second = std::stod(e.at("time"));
    }
    if (e.at("kind") == "info" &&
        e.at("text").find("repl: refused set hip.K 100") != std::string::npos)
      t_refused = std::stod(e.at("time"));
  }
  EXPECT_GT(t_set, 0);
  EXPECT_GE(t_refused, t_set);
  EXPECT_GE(t_second, t_refused);
  const std::string all_events = slurp(session / "events.csv");
  EXPECT_NE(all_events.find("repl: hip.K 0 -> 40 Nm/rad (ramp 0.8 s)"), std::string::npos);
  EXPECT_NE(all_events.find("repl: refused set knee.K 120"), std::string::npos);

  const auto rows = read_csv(session / "idle.csv");
  ASSERT_FALSE(rows.empty());
  bool between = false, reached = false;
  double last = 0;
  for (const auto& r : rows) {
    if (r.at("exo") != "A") continue;
    const double t = std::stod(r.at("time")), k = std::stod(r.at("coupling_k_hip_l"));
    if (t < t_set) {
      EXPECT_EQ(k, 0) << "before the change, t = " << t;
      continue;
    }
    if (t >= t_second) break;
    EXPECT_GE(k, last - 1e-9) << "the ramp in never goes back, t = " << t;
    between = between || (k > 1 && k < 39);
    reached = reached || std::abs(k - 40) < 1e-9;
    last = k;
  }
  EXPECT_TRUE(between) << "no row in the middle of the ramp";
  EXPECT_TRUE(reached) << "the ramp never reached 40";

  // The history file holds what was typed.
  EXPECT_NE(slurp(history).find("hip.K"), std::string::npos);
}

// A command stuck where the sandbox's hook cannot stop it (a loop of pattern matches, each long
// in C): Ctrl-C is not taken, so the watchdog ramps the REPL's coupling out on the loop's side and
// a second Ctrl-C closes the session without the stuck command; the terminal comes back sane.
TEST(ReplOnTerminal, AStuckCommandStillEndsOnCtrlC) {
  exodyad::script::test::enter_source_dir();
  exodyad::script::test::TempDir dir;
  const std::filesystem::path session = dir.path() / "session";
  ReplOnPty repl(session, dir.path() / "history");
  ASSERT_TRUE(repl.started());
  repl.read_until("\n> ", 60);
  EXPECT_NE(repl.type("set hip.K 40").find("hip.K 0 -> 40"), std::string::npos);
  repl.send("print('stuck') local s = string.rep('a', 999) while true do s:find('.-.-b') end\r");
  repl.read_until("stuck\r\n");
  repl.send("\x03");
  const std::string told = repl.read_until("Ctrl-C again: at once");
  EXPECT_NE(told.find("has not come back"), std::string::npos) << told;
  // The ramp-out is the loop's to start: the second Ctrl-C waits until the session writer has
  // its event, or a slow loop (a sanitizer's) would be abandoned before it ramped.
  const auto ramp_logged = [&] {
    const std::string text = slurp(session / "events.csv");
    return text.find(",operator,coupling.joint.k.hip_l,") != std::string::npos;
  };
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!ramp_logged() && std::chrono::steady_clock::now() < give_up)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  repl.send("\x03");
  std::string rest;
  EXPECT_EQ(repl.wait_exit(rest), 130) << rest;
  EXPECT_NE(rest.find("session closed without it"), std::string::npos) << rest;
  const auto events = read_csv(session / "events.csv");
  bool to_none = false, abandoned = false;
  for (const auto& e : events) {
    const auto cell = [&e](const char* name) {
      const auto it = e.find(name);
      return it == e.end() ? std::string() : it->second;
    };
    abandoned = abandoned || cell("text").rfind("session abandoned: ", 0) == 0;
    to_none = to_none || (cell("key") == "coupling.joint.k.hip_l" && cell("new_value") == "0" &&
                          cell("source") == "operator");
  }
  EXPECT_TRUE(abandoned);
  EXPECT_TRUE(to_none);  // the coupling ramped out with source operator, not by the command
}

// The history file carries what was typed into the next session (^P: the previous line).
TEST(ReplOnTerminal, HistoryIsKeptAcrossSessions) {
  exodyad::script::test::enter_source_dir();
  exodyad::script::test::TempDir dir;
  const std::filesystem::path history = dir.path() / "history";
  for (int session = 0; session < 2; ++session) {
    ReplOnPty repl(dir.path() / ("session" + std::to_string(session)), history);
    ASSERT_TRUE(repl.started());
    repl.read_until("\n> ", 60);
    if (session == 0) {
      EXPECT_NE(repl.type("6 * 7").find("\n42"), std::string::npos);
    } else {
      repl.send("\x10\x10");  // ^P twice: the line before the quit of the session before
      EXPECT_NE(repl.type("").find("\n42"), std::string::npos);
    }
    repl.send("quit\r");
    std::string rest;
    EXPECT_EQ(repl.wait_exit(rest), 0) << rest;
  }
}

// exodyad run --repl: the same prompt while a protocol's trial runs, the protocol's limits, the
// trial's coupling as the starting point; quit ends the run as a first Ctrl-C does.
TEST(ReplDuringRun, ChangesTheRunningTrialWithinTheProtocolsLimits) {
  exodyad::script::test::enter_source_dir();
  exodyad::script::test::TempDir dir;
  const std::filesystem::path protocol = dir.path() / "p.lua";
  std::ofstream(protocol) << "protocol{ name = 'repl_run', limits = { coupling = { joint_K_max = "
                             "60 } } }\n"
                             "trial{ name = 'walk', duration = 60, coupling = joint{ hip = { K = "
                             "20 } } }\n";
  const std::filesystem::path session = dir.path() / "session";
  ReplOnPty repl(session, dir.path() / "history", protocol);
  ASSERT_TRUE(repl.started());
  repl.read_until("\n> ", 60);
  const std::string coupling = repl.type("coupling");
  EXPECT_NE(coupling.find("target: joint, bidirectional, K hip 20, knee 0 Nm/rad"),
            std::string::npos)
      << coupling;
  EXPECT_NE(coupling.find("joint K <= 60 Nm/rad"), std::string::npos) << coupling;
  const std::string refused = repl.type("set hip.K 70");
  EXPECT_NE(refused.find("above the protocol's limit 60 Nm/rad"), std::string::npos) << refused;
  // Steps are measured from what the users feel: the trial's ramp to 20 ends first.
  wait_applied(repl, "applied K 20.0 0.0 20.0 0.0 Nm/rad");
  EXPECT_NE(repl.type("set hip.K 25").find("hip.K 20 -> 25 Nm/rad (ramp 0.1 s)"),
            std::string::npos);
  const std::string state = repl.type_until("state", "trial 1 'walk'");
  EXPECT_NE(state.find("trial 1 'walk'"), std::string::npos) << state;
  repl.send("quit\r");
  std::string rest;
  EXPECT_EQ(repl.wait_exit(rest), 130) << rest;  // interrupted by the operator, ramped out
  const std::string events = slurp(session / "events.csv");
  EXPECT_NE(events.find(",1,,param_change,repl,coupling.joint.k.hip_l,20,25,"), std::string::npos)
      << events;
  EXPECT_NE(events.find("trial_end,,,,,walk"), std::string::npos) << events;
}

// Between a protocol's trials the REPL leaves the coupling alone (the protocol holds
// transparency there).
TEST(ReplDuringRun, RefusesChangesBetweenTrials) {
  exodyad::script::test::enter_source_dir();
  exodyad::script::test::TempDir dir;
  const std::filesystem::path protocol = dir.path() / "p.lua";
  std::ofstream(protocol) << "rest(60)\n";
  ReplOnPty repl(dir.path() / "session", dir.path() / "history", protocol);
  ASSERT_TRUE(repl.started());
  repl.read_until("\n> ", 60);
  const std::string refused = repl.type("set hip.K 10");
  EXPECT_NE(refused.find("refused: no trial is running"), std::string::npos) << refused;
  repl.send("quit\r");
  std::string rest;
  EXPECT_EQ(repl.wait_exit(rest), 130) << rest;
}

// Input that is not a terminal (a pipe): the same REPL, prompts printed, end of input ends the
// session cleanly.
TEST(ReplOnPipe, EndOfInputClosesTheSession) {
  exodyad::script::test::enter_source_dir();
  exodyad::script::test::TempDir dir;
  const std::filesystem::path session = dir.path() / "session";
  const std::string cmd =
      "printf 'set K 20\\nnow() > 0\\nkeys\\nmark walking well\\noff\\n' | EXODYAD_HISTORY= " +
      std::string(EXODYAD_BINARY_DIR) + "/src/cli/exodyad repl --out " + session.string() + " > " +
      (dir.path() / "out").string() + " 2>&1";
  const int raw = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(raw));
  const std::string out = slurp(dir.path() / "out");
  EXPECT_EQ(WEXITSTATUS(raw), 0) << out;
  EXPECT_NE(out.find("K 0 -> 20 Nm/rad (ramp 0.4 s)"), std::string::npos) << out;
  EXPECT_NE(out.find("> true"), std::string::npos) << out;
  EXPECT_NE(out.find("neutral_cm.x"), std::string::npos) << out;  // keys
  EXPECT_NE(out.find("off: joint, bidirectional, K 20 Nm/rad, C 0 Nms/rad -> none (ramp 0.4 s)"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("session complete"), std::string::npos) << out;
  const std::string events = slurp(session / "events.csv");
  EXPECT_NE(events.find("param_change,repl,coupling.joint.k.knee_r,0,20"), std::string::npos);
  EXPECT_NE(events.find("param_change,repl,coupling.joint.k.knee_r,20,0"), std::string::npos);
  EXPECT_NE(events.find("mark,,,,,walking well"), std::string::npos);
}

TEST(ReplHelp, ListsTheVocabularyAndTheKeys) {
  exodyad::script::test::TempDir dir;
  const std::string cmd = std::string(EXODYAD_BINARY_DIR) + "/src/cli/exodyad repl --help > " +
                          (dir.path() / "out").string();
  const int raw = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(raw));
  EXPECT_EQ(WEXITSTATUS(raw), 0);
  const std::string out = slurp(dir.path() / "out");
  for (const char* s : {"set KEY VALUE", "state", "coupling", "quit", "keys", "off", "mark TEXT",
                        "--max-step", "--history", "EXODYAD_HISTORY", "neutral_deg", "Kx"})
    EXPECT_NE(out.find(s), std::string::npos) << s;
  const std::string bad =
      std::string(EXODYAD_BINARY_DIR) + "/src/cli/exodyad repl --max-step 0 2>/dev/null >/dev/null";
  const int b = std::system(bad.c_str());
  ASSERT_TRUE(WIFEXITED(b));
  EXPECT_EQ(WEXITSTATUS(b), 2);
}

}  // namespace
