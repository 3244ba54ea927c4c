// The start on real exos as an operator lives it, across processes over vcan: `exodyad sim` plays
// both X2s (its stdin is the hands on the handles), `exodyad run` on a description with
// simulated = false runs on a pseudo-terminal (its keyboard is the test), and this process
// listens on both buses. The run asks for each button; the test presses and releases it in the
// simulator when asked; at the torque prompt no drive has been sent a controlword that enables
// operation, and only after 'yes' one is. No timing is asserted: the guest is emulated.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "can/socketcan_bus.hpp"
#include "vcan/child_process.hpp"
#include "vcan/lab_on_vcan.hpp"

namespace exodyad::vcan_test {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using SteadyClock = std::chrono::steady_clock;

// `exodyad run ...` on a pseudo-terminal: what it printed, what is typed.
class RunOnPty {
 public:
  explicit RunOnPty(std::vector<std::string> args) {
    args.insert(args.begin(), exodyad_binary());
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_ = ::forkpty(&master_, nullptr, nullptr, nullptr);
    if (pid_ == 0) {
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
  }
  ~RunOnPty() {
    if (pid_ > 0 && !exited_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    if (master_ >= 0) ::close(master_);
  }
  // Reads for at most `timeout`; false at the end of the output.
  bool read_some(Seconds timeout) {
    pollfd p{master_, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(timeout.count() * 1000)) <= 0) return true;
    char buf[4096];
    const ssize_t n = ::read(master_, buf, sizeof buf);
    if (n <= 0) return false;
    out_.append(buf, static_cast<std::size_t>(n));
    return true;
  }
  bool wait_for(const std::string& needle, Seconds timeout, std::size_t from = 0) {
    const auto end =
        SteadyClock::now() + std::chrono::duration_cast<SteadyClock::duration>(timeout);
    while (out_.find(needle, from) == std::string::npos) {
      if (SteadyClock::now() >= end || !read_some(100ms)) return false;
    }
    return true;
  }
  void type(const std::string& line) {
    const std::string bytes = line + "\r";
    ASSERT_EQ(::write(master_, bytes.data(), bytes.size()), static_cast<ssize_t>(bytes.size()));
  }
  std::optional<int> wait_exit(Seconds timeout) {
    const auto end =
        SteadyClock::now() + std::chrono::duration_cast<SteadyClock::duration>(timeout);
    while (SteadyClock::now() < end) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        exited_ = true;
        while (read_some(100ms) && SteadyClock::now() < end) {
        }
        return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
      }
      (void)read_some(100ms);
    }
    return std::nullopt;
  }
  const std::string& out() const { return out_; }

 private:
  pid_t pid_ = -1;
  int master_ = -1;
  bool exited_ = false;
  std::string out_;
};

// Every RPDO1 (COB-ID 0x200 + drive node 1..4: the controlword first in both layouts) on both
// buses whose controlword commands "enable operation" (bits 0-3 set, no fault reset), counted
// from the moment this listener saw the bus.
class EnableListener {
 public:
  EnableListener() {
    for (const char* name : {"vcan0", "vcan1"}) buses_.push_back(can::SocketCanBus::open(name));
    for (auto& bus : buses_) threads_.emplace_back([this, b = bus.get()] { listen(*b); });
  }
  ~EnableListener() {
    stop_ = true;
    for (auto& t : threads_) t.join();
  }
  int enables() const { return enables_.load(); }
  int frames() const { return frames_.load(); }

 private:
  void listen(can::Bus& bus) {
    can::Frame f;
    while (!stop_.load()) {
      if (bus.receive(f, can::Clock::now() + std::chrono::milliseconds(50)) !=
          can::ReceiveStatus::Frame)
        continue;
      ++frames_;
      const std::uint32_t id = f.id;
      if (f.extended || f.rtr || id < 0x201 || id > 0x204 || f.dlc < 2) continue;
      const unsigned cw = unsigned{f.data[0]} | unsigned{f.data[1]} << 8;
      if ((cw & 0x8Fu) == 0x0Fu) ++enables_;
    }
  }
  std::vector<std::unique_ptr<can::SocketCanBus>> buses_;
  std::vector<std::thread> threads_;
  std::atomic<bool> stop_{false};
  std::atomic<int> enables_{0}, frames_{0};
};

// "button test: exo A: press the e-stop (red button)" -> "press A red".
std::string hands_for(const std::string& line) {
  const std::string exo = line.substr(17, 1);
  const std::string verb = line.find(": press the ") != std::string::npos ? "press" : "release";
  const std::string color = line.find("(red button)") != std::string::npos ? "red" : "green";
  return verb + " " + exo + " " + color + "\n";
}

TEST(OperatorOnVcan, TheButtonTestAndThePromptComeBeforeAnyEnableOperation) {
  EXODYAD_REQUIRE_VCAN("vcan0");
  EXODYAD_REQUIRE_VCAN("vcan1");
  // 50 Hz: what is tested is the order of the start, not the rate (in the emulated guest on a
  // busy host the strain-gauge PDOs came too late for the zeroing at 100 Hz).
  ChildProcess sim(
      {exodyad_binary(), "sim", "--bus-a", "vcan0", "--bus-b", "vcan1", "--period", "20"}, true,
      ChildProcess::Stderr::ToStdout);
  ASSERT_TRUE(sim.wait_for_output("exodyad sim: ready", 60s)) << sim.output();
  const fs::path dir =
      fs::path(::testing::TempDir()) / ("exodyad-vcan-operator-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "hw.lua") << lab_on_vcan("{ drive_mode = \"cst\", pdo_layout = \"compact\" }",
                                               50);
  std::ofstream(dir / "protocol.lua")
      << "trial{ name = 'transparent', duration = 1, coupling = joint{ K = 0 } }\n";
  {
    std::string out;
    const ExitInfo c = calibrate_on_vcan(dir / "hw.lua", out);
    ASSERT_TRUE(c.exited && c.code == 0) << c.describe() << "\n"
                                         << out << "\nsim:\n"
                                         << sim.output();
  }
  const EnableListener listener;
  RunOnPty run({"run", (dir / "protocol.lua").string(), "--hw", (dir / "hw.lua").string(),
                "--no-display", "--quiet", "--out", (dir / "session").string()});

  // The operator follows the button test's instructions at the simulated handles.
  std::size_t done = 0;
  const auto until = SteadyClock::now() + 300s;
  while (run.out().find("enable torque?") == std::string::npos && SteadyClock::now() < until) {
    ASSERT_TRUE(run.read_some(100ms)) << run.out();
    for (std::size_t eol; (eol = run.out().find('\n', done)) != std::string::npos; done = eol + 1) {
      std::string line = run.out().substr(done, eol - done);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line.rfind("button test: exo ", 0) != 0) continue;
      if (line.find(": press the ") != std::string::npos ||
          line.find(": release") != std::string::npos)
        sim.write_stdin(hands_for(line));
      // The user holds the dead-man switch again once the run saw it released.
      if (line.ends_with("dead-man switch released"))
        sim.write_stdin("press " + line.substr(17, 1) + " green\n");
    }
  }
  ASSERT_THAT(run.out(), HasSubstr("enable torque?")) << run.out() << "\nsim:\n" << sim.output();
  EXPECT_THAT(run.out(), HasSubstr("button test passed"));
  EXPECT_TRUE(sim.wait_for_output("exodyad sim: exo B: handle: red released", 30s)) << sim.output();

  // At the prompt: the drives were configured and are held at Switched On, none told to enable.
  EXPECT_GT(listener.frames(), 0);
  EXPECT_EQ(listener.enables(), 0) << "an RPDO enabled operation before the answer";
  std::size_t from = run.out().size();
  run.type("yes");  // refused: the button test's e-stop presses latched faults
  ASSERT_TRUE(run.wait_for("'clear' first", 60s, from)) << run.out().substr(from);
  from = run.out().size();
  run.type("clear");
  ASSERT_TRUE(run.wait_for("faults cleared (emergency_stop)", 60s, from)) << run.out().substr(from);
  EXPECT_EQ(listener.enables(), 0);
  run.type("yes");
  const std::optional<int> status = run.wait_exit(300s);
  ASSERT_TRUE(status.has_value()) << run.out();
  EXPECT_GT(listener.enables(), 0) << "no enable operation after 'yes'";
  // The trial itself may stop with strain_saturated: the open finding of real time across
  // processes in the guest (Commissioning's disabled hard-coupled trial), not what this test is
  // about. Any other end is a failure.
  const bool saturated = run.out().find("(stop exo): strain_saturated") != std::string::npos;
  EXPECT_TRUE(*status == 0 || (*status == 4 && saturated)) << *status << "\n" << run.out();
  std::printf("[ measured ] the run after 'yes': exit %d%s\n", *status,
              saturated ? " (strain_saturated in the trial)" : "");

  std::ifstream events_file(dir / "session" / "events.csv");
  const std::string events{std::istreambuf_iterator<char>(events_file), {}};
  for (const char* exo : {"A", "B"})
    for (const char* seen : {"dead-man switch pressed", "dead-man switch released",
                             "e-stop pressed", "e-stop released"})
      EXPECT_THAT(events, HasSubstr(std::string("button test: exo ") + exo + " " + seen));
  const std::size_t answer = events.rfind(",answer,");
  const std::size_t enabled = events.find("torque enable requested");
  ASSERT_NE(answer, std::string::npos) << events;
  ASSERT_NE(enabled, std::string::npos) << events;
  EXPECT_LT(answer, enabled) << events;
  EXPECT_THAT(events, HasSubstr("faults cleared by the operator"));
  sim.signal(SIGTERM);
  EXPECT_TRUE(sim.wait(30s).has_value());
}

}  // namespace
}  // namespace exodyad::vcan_test
