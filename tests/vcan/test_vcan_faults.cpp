// SIGKILL of the engine: the drives stop by themselves. `exodyad sim` plays both X2s
// on vcan0 and vcan1 in one process, the engine (vcan_engine: real-time loop at 100 Hz, torque
// on, hard coupling) drives them from another; the test kills the engine with SIGKILL, which leaves
// it no chance to do anything, and checks that every simulated drive reaches Fault by its own
// heartbeat consumer (0x1016, configured by the engine at start-up) within the configured time.
//
// The guest is emulated and noisy: the only timing bound asserted is the consumer time's own
// meaning (no drive faults before the last heartbeat can have timed out; all have faulted
// within the consumer time plus scheduling slack), as in test_vcan_canopen.
#include <gtest/gtest.h>
#include <signal.h>
#include <time.h>

#include <map>
#include <string>

#include "devices/x2_config.hpp"
#include "vcan/child_process.hpp"

namespace exodyad::vcan_test {
namespace {

// Beyond the timeout: the sim's state poll (10 ms), the pipe, and what the emulator and a busy
// host add to a wake-up.
constexpr std::int64_t kSlackMs = 1500;
constexpr int kGuestConsumerMs = 1000;

std::int64_t monotonic_ms() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return std::int64_t{t.tv_sec} * 1000 + t.tv_nsec / 1000000;
}

TEST(VcanFaults, SigkillOfTheEngineLeavesEveryDriveToStopByItself) {
  EXODYAD_REQUIRE_VCAN("vcan0");
  EXODYAD_REQUIRE_VCAN("vcan1");
  const devices::X2Config hw;  // what both the engine and the sim use, but for:
  // The heartbeat consumer times: the emulated guest on a busy host can stall its processes
  // for more than the X2's 150 ms, so the engine configures this into its drives (0x1016) and
  // into its own supervision of the nodes. What is tested is the same: the drives stop by
  // themselves within the time the engine configured.
  const int consumer_ms = kGuestConsumerMs;
  const int producer_ms = hw.heartbeat.master_period_ms;
  ASSERT_GT(consumer_ms, 0);

  ChildProcess sim(
      {exodyad_binary(), "sim", "--bus-a", "vcan0", "--bus-b", "vcan1", "--period", "10"}, false,
      ChildProcess::Stderr::ToStdout);
  ASSERT_TRUE(sim.wait_for_output("exodyad sim: ready", 60s)) << sim.output();
  ChildProcess engine({helper("vcan_engine"), "vcan0", "vcan1", EXODYAD_SOURCE_DIR "/hw/x2.urdf",
                       std::to_string(consumer_ms)},
                      false, ChildProcess::Stderr::ToStdout);
  const bool running = engine.wait_for_output("running at", 180s);
  if (!running) {  // all the sim has to say (its skipped periods at the end), for the message
    sim.signal(SIGTERM);
    sim.wait(20s);
    sim.read_to_eof(5s);
  }
  ASSERT_TRUE(running) << "engine:\n" << engine.output() << "\nsim:\n" << sim.output();
  const std::size_t at = engine.output().find("running at");
  ASSERT_TRUE(engine.wait_for_output("\n", 5s, at));
  const std::string state = engine.output().substr(at, engine.output().find('\n', at) - at);
  std::printf("[ measured ] engine before the kill: %s\n", state.c_str());

  // Every drive of both exos was enabled, none has faulted.
  const auto name = [&](int exo, int joint) {
    return std::string("exodyad sim: exo ") + (exo == 0 ? "A" : "B") + ": drive " +
           devices::joint_name(joint) + " (node " + std::to_string(hw.drive_nodes[joint]) + "): ";
  };
  // (the sim polls its drives every 10 ms: its lines can come after the engine's)
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 4; ++j)
      EXPECT_TRUE(sim.wait_for_output(name(i, j) + "switched on -> operation enabled", 10s))
          << name(i, j) << "\n"
          << sim.output();
  ASSERT_EQ(sim.output().find("-> fault"), std::string::npos) << sim.output();

  const std::size_t from = sim.output().size();
  const std::int64_t killed = monotonic_ms();
  engine.signal(SIGKILL);
  const auto exit = engine.wait(10s);
  ASSERT_TRUE(exit.has_value());
  EXPECT_EQ(exit->signal, SIGKILL) << exit->describe();

  // Collect the "-> fault" line of each drive, with the time it arrived.
  std::map<std::string, std::int64_t> faulted;
  const std::int64_t deadline = killed + consumer_ms + kSlackMs + 3000;
  while (faulted.size() < 8 && monotonic_ms() < deadline) {
    std::size_t lines = 0;
    for (char ch : sim.output()) lines += ch == '\n';
    sim.wait_for_lines(lines + 1, 20ms);
    const std::int64_t now = monotonic_ms();
    const std::string tail = sim.output().substr(from);
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 4; ++j) {
        const std::string who = name(i, j);
        if (faulted.count(who)) continue;
        const std::size_t at = tail.find(who);
        for (std::size_t p = at; p != std::string::npos; p = tail.find(who, p + 1)) {
          const std::size_t eol = tail.find('\n', p);
          if (eol == std::string::npos) break;
          const std::string line = tail.substr(p, eol - p);
          if (line.size() >= 8 && line.compare(line.size() - 8, 8, "-> fault") == 0) {
            faulted[who] = now - killed;
            break;
          }
        }
      }
  }
  ASSERT_EQ(faulted.size(), 8u) << "not every drive reached Fault by itself:\n"
                                << sim.output().substr(from);
  std::int64_t first = 1 << 30, last = 0;
  for (const auto& [who, ms] : faulted) {
    first = std::min(first, ms);
    last = std::max(last, ms);
    // Not before the consumer time after the last heartbeat the engine can have sent (at most
    // one producer period before the kill), and within the consumer time plus the slack.
    EXPECT_GE(ms, consumer_ms - producer_ms - 5) << who;
    EXPECT_LE(ms, consumer_ms + kSlackMs) << who;
  }
  std::printf(
      "[ measured ] SIGKILL of the engine: all 8 drives in Fault by their heartbeat "
      "consumer (%d ms) %lld..%lld ms after the kill (as the sim reported them)\n",
      consumer_ms, static_cast<long long>(first), static_cast<long long>(last));

  sim.signal(SIGTERM);
  const auto sim_exit = sim.wait(20s);
  ASSERT_TRUE(sim_exit.has_value());
  EXPECT_TRUE(sim_exit->exited && sim_exit->code == 0) << sim_exit->describe();
}

}  // namespace
}  // namespace exodyad::vcan_test
