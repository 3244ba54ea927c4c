// A CANopen master process and a slave process (four CiA 402 drive nodes)
// over vcan0: NMT boot-up and reset, SDO configuration, 10 s of SYNC + PDO
// exchange at 333 Hz on the real clock, then the death of one side seen by
// the other's heartbeat supervision. The helpers are vcan_canopen_master and
// vcan_canopen_slave; this test starts, kills and judges them.
//
// The guest is emulated and noisy: waits are generous, and the only timing
// bound asserted is the heartbeat timeout's own meaning (no loss declared
// before the timeout elapsed, one declared after the kill within the timeout
// plus scheduling slack).
#include <gtest/gtest.h>
#include <signal.h>

#include <map>
#include <sstream>
#include <string>

#include "vcan/child_process.hpp"

namespace exodyad::vcan_test {
namespace {

constexpr int kHeartbeatTimeoutMs = 500;
// Beyond the timeout: one master cycle (3 ms) plus what the emulator and a
// busy host add to a wake-up.
constexpr std::int64_t kSlackMs = 1500;
const std::vector<std::string> kNodes = {"1", "2", "3", "4"};

std::int64_t monotonic_ns() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return std::int64_t{t.tv_sec} * 1000000000 + t.tv_nsec;
}

// "key value key value ..." after a prefix, e.g. the master's run line.
std::map<std::string, std::int64_t> fields(const std::string& line, const std::string& prefix) {
  std::map<std::string, std::int64_t> out;
  std::istringstream in(line.substr(prefix.size()));
  std::string key;
  std::int64_t value = 0;
  while (in >> key >> value) out[key] = value;
  return out;
}

std::string line_starting(const ChildProcess& p, const std::string& prefix) {
  for (const auto& l : p.lines())
    if (l.rfind(prefix, 0) == 0) return l;
  return {};
}

void expect_line(ChildProcess& p, const std::string& line, Seconds timeout) {
  ASSERT_TRUE(p.wait_for_output(line + "\n", timeout))
      << p.name() << " did not print '" << line << "'; output:\n"
      << p.output();
}

std::vector<std::string> master_argv(const std::string& cycles, const std::string& then) {
  return {helper("vcan_canopen_master"),
          "vcan0",
          "--nodes",
          "1,2,3,4",
          "--cycles",
          cycles,
          "--rate",
          "333",
          "--heartbeat-timeout-ms",
          std::to_string(kHeartbeatTimeoutMs),
          "--then",
          then};
}

std::vector<std::string> slave_argv() {
  std::vector<std::string> argv = {helper("vcan_canopen_slave"), "vcan0"};
  argv.insert(argv.end(), kNodes.begin(), kNodes.end());
  return argv;
}

TEST(CanopenVcan, TenSecondsOfPdoExchangeAt333HzThenSlaveDeathIsDetected) {
  EXODYAD_REQUIRE_VCAN("vcan0");
  ChildProcess master(master_argv("3330", "wait-loss"));  // 3330 cycles at 333 Hz = 10 s
  expect_line(master, "ready", 60s);
  ChildProcess slave(slave_argv());
  expect_line(slave, "ready", 60s);

  // NMT boot-up, reset node and the new boot-up; SDO configuration (the
  // master also checks SDO reads and an abort, failing otherwise).
  for (const auto& n : kNodes) {
    expect_line(master, "booted " + n, 60s);
    expect_line(master, "rebooted " + n, 60s);
    expect_line(master, "configured " + n, 120s);
  }
  expect_line(master, "operational", 60s);
  expect_line(master, "switched-on", 60s);  // the master fails if torque flows before enable
  expect_line(master, "enabled", 60s);
  for (const auto& n : kNodes) {
    expect_line(slave, "nmt " + n + " operational", 10s);
    expect_line(slave, "state " + n + " operation enabled", 10s);
  }
  expect_line(master, "waiting-for-loss", 120s);

  const std::string run = line_starting(master, "run ");
  ASSERT_FALSE(run.empty()) << master.output();
  auto r = fields(run, "run ");
  EXPECT_EQ(r["cycles"], 3330) << run;
  EXPECT_EQ(r["lost"], 0) << "TPDOs missing at the next SYNC: " << run;
  EXPECT_EQ(r["mismatched"], 0) << "actual values not echoing the command: " << run;
  EXPECT_EQ(r["send-failures"], 0) << run;
  EXPECT_EQ(r["unexpected-events"], 0) << master.output();
  std::cout << "[ master   ] " << run << "\n";

  const std::int64_t killed_at = monotonic_ns();
  slave.signal(SIGKILL);
  auto end = slave.wait(30s);
  ASSERT_TRUE(end.has_value());
  EXPECT_EQ(end->signal, SIGKILL) << end->describe();

  ASSERT_TRUE(master.wait_for_output("done\n", 60s)) << master.output();
  for (const auto& n : kNodes) {
    const std::string prefix = "heartbeat-lost " + n + " ";
    const std::string line = line_starting(master, prefix);
    ASSERT_FALSE(line.empty()) << "node " << n << " loss not reported:\n" << master.output();
    auto f = fields(line, prefix);
    const std::int64_t after_kill_ms = (f["at-ns"] - killed_at) / 1000000;
    EXPECT_GE(f["silent-ms"], kHeartbeatTimeoutMs) << "declared lost before its timeout: " << line;
    EXPECT_GE(f["at-ns"], killed_at) << "declared lost while the slave was alive: " << line;
    EXPECT_LE(after_kill_ms, kHeartbeatTimeoutMs + kSlackMs) << line;
    std::cout << "[ master   ] " << line << " (" << after_kill_ms << " ms after the kill)\n";
  }
  auto master_end = master.wait(30s);
  ASSERT_TRUE(master_end.has_value());
  EXPECT_TRUE(master_end->exited && master_end->code == 0) << master_end->describe() << "\n"
                                                           << master.output();
}

// The other direction: every drive supervises the master's heartbeat
// (0x1016, written by configure_drive) and goes to Fault by itself when the
// master process dies.
TEST(CanopenVcan, DrivesFaultByThemselvesWhenTheMasterDies) {
  EXODYAD_REQUIRE_VCAN("vcan0");
  ChildProcess master(master_argv("333", "hold"));
  expect_line(master, "ready", 60s);
  ChildProcess slave(slave_argv());
  expect_line(slave, "ready", 60s);
  expect_line(master, "holding", 240s);
  for (const auto& n : kNodes) expect_line(slave, "state " + n + " operation enabled", 10s);
  const std::size_t from = slave.output().size();

  master.signal(SIGKILL);
  auto end = master.wait(30s);
  ASSERT_TRUE(end.has_value());
  for (const auto& n : kNodes) {
    // Master node id 80 (MasterConfig default, CORC's).
    EXPECT_TRUE(slave.wait_for_output("master-lost " + n + " producer 80\n", 30s, from))
        << slave.output().substr(from);
    EXPECT_TRUE(slave.wait_for_output("state " + n + " fault\n", 30s, from))
        << slave.output().substr(from);
  }
}

}  // namespace
}  // namespace exodyad::vcan_test
