// The session a fixed seed makes, byte for byte: the SHA-256 of every CSV a short protocol (one
// trial of each kind of coupling, a rest, visual feedback) leaves in its folder, on the stepped
// simulated dyad through the whole chain (EngineHost, the engine, the CANopen nodes, the log).
// A change that is meant to keep behaviour (a refactoring) must keep these digests; a change
// that is meant to change the logs (a new column, a controller fix) updates them in its own
// commit and says why. session.json is left out: it holds the start time and the folder's path.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "hardware/hardware.hpp"
#include "host/engine_host.hpp"
#include "log/sha256.hpp"
#include "script/protocol_runner.hpp"
#include "script_test_support.hpp"

namespace exodyad::script {
namespace {

namespace fs = std::filesystem;

constexpr const char* kProtocol =
    "protocol{ name = 'digest' }\n"
    "trial{ name = 'free', duration = 3 }\n"
    "rest(1)\n"
    "trial{ name = 'hard', duration = 4, coupling = joint{ K = 70, C = 10 } }\n"
    "trial{ name = 'led', duration = 4, coupling = joint{ K = 100, C = 10,\n"
    "  direction = 'b_follows_a' },\n"
    "  feedback = { user = 'A', leg = 'left', scale = { x = 1.35, y = 1.20 } } }\n"
    "trial{ name = 'task', duration = 3, coupling = task{ Ky = 250, Cy = 50,\n"
    "  direction = 'b_follows_a' } }\n"
    "mark('end')\n";

// Recorded on main before the engine was split into parts (seed 1, hw/sim-dyad.lua).
const std::map<std::string, std::string> kRecorded = {
    {"events.csv", "07bad8203a2b6bfbe1fd50f9801481217033172bda2dee7a1cf93c9f74c7684f"},
    {"idle.csv", "6bff343dade929a2533f8d867f414dac673304a7f6ea32df0c4b4fda55e40965"},
    {"trial_01_free.csv", "9b39656d4b04cb9aca43de50b897c0951129d0afe611b0dd860d4bdee6141f45"},
    {"trial_02_hard.csv", "0608068571f1b105226d141ec9bd012112f323e1951852c711f8b7b2f67fcc45"},
    {"trial_03_led.csv", "01cfcd69f1e0a314ce6f6eccc40bf85e610b86d4b5e0c853e3ef2e04f4f33b85"},
    {"trial_04_task.csv", "1fd3f96ffe0d4d944d729857a01998f92c8e04caec187a7e81e62c522bad738b"},
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(SessionDigest, AFixedSeedMakesTheRecordedBytes) {
#if !defined(__OPTIMIZE__) || defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  GTEST_SKIP() << "the digests are of the optimized build's arithmetic";
#endif
  test::enter_source_dir();
  test::TempDir dir;
  HardwareDescription hw = load_hardware("hw/sim-dyad.lua");
  hw.simulator.seed = 1;
  std::ostringstream out;
  EngineHostOptions o;
  o.clock = engine::ClockKind::kStepped;
  o.session.info.protocol_name = "digest";
  o.session.out_dir = dir.path() / "session";
  o.session.sync_on_flush = false;
  o.out = &out;
  RunResult result;
  {
    EngineHost host(hw, std::move(o));
    RunOptions ro;
    ro.prompts = PromptMode::AssumeYes;
    ro.sandbox.print = [](std::string_view) {};
    result = run_protocol(dir.write("digest.lua", kProtocol), host, ro);
    ASSERT_TRUE(host.finish());
  }
  ASSERT_EQ(result.status, RunStatus::Completed) << result.error;

  // The protocol's temporary path (in events.csv's "protocol ..." line) is the one varying part.
  const std::string tmp = dir.path().string();
  std::map<std::string, std::string> made;
  for (const auto& f : fs::directory_iterator(dir.path() / "session")) {
    if (f.path().extension() != ".csv") continue;
    std::string bytes = slurp(f.path());
    for (std::size_t at; (at = bytes.find(tmp)) != std::string::npos;)
      bytes.replace(at, tmp.size(), "TMP");
    made[f.path().filename().string()] = log::sha256_hex(bytes);
  }
  std::string as_code;
  for (const auto& [name, digest] : made)
    as_code += "    {\"" + name + "\", \"" + digest + "\"},\n";
  EXPECT_EQ(made, kRecorded) << "the session's bytes changed; if that is meant, record:\n"
                             << as_code;
}

}  // namespace
}  // namespace exodyad::script
