// `exodyad calibrate` and run's calibration refusals, the built binary: the statuses and messages
// exodyad(1) documents, and that a refusal writes nothing.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "cli/run_child.hpp"

namespace {

namespace fs = std::filesystem;
using exodyad::script::test::Child;
using exodyad::script::test::TempDir;

constexpr const char* kStuck =
    "return { simulated = true, simulator = { A = { sensors = { strain_stuck = { left_hip = 0, "
    "left_knee = 0, right_hip = 1, right_knee = 0 } } } } }\n";

class CalibrateCli : public ::testing::Test {
 protected:
  void SetUp() override { exodyad::script::test::enter_source_dir(); }
  TempDir dir_;
};

TEST_F(CalibrateCli, WritesTheFileBesideTheDescription) {
  const fs::path hw = dir_.write("lab.lua", "return { simulated = true }\n");
  Child c(dir_, {"calibrate", "--hw", hw.string(), "--yes", "all"});
  ASSERT_EQ(c.wait_at_most(std::chrono::seconds(60)), 0) << c.err();
  EXPECT_NE(
      c.out().find("calibration written to " + (dir_.path() / "lab.calibration.lua").string()),
      std::string::npos)
      << c.out();
  EXPECT_TRUE(fs::exists(dir_.path() / "lab.calibration.lua"));
}

TEST_F(CalibrateCli, AStuckGaugeExitsWith6AndWritesNothing) {
  const fs::path hw = dir_.write("lab.lua", kStuck);
  Child c(dir_, {"calibrate", "--hw", hw.string(), "--yes", "strain"});
  EXPECT_EQ(c.wait_at_most(std::chrono::seconds(60)), 6);
  EXPECT_NE(c.err().find("exodyad calibrate: strain: exo A right hip strain gauge read the same "
                         "value throughout the 2 s window (stuck"),
            std::string::npos)
      << c.err();
  EXPECT_FALSE(fs::exists(dir_.path() / "lab.calibration.lua"));
}

// Without --yes and with no operator (stdin /dev/null) the first prompt is not answered yes.
TEST_F(CalibrateCli, AnUnansweredPromptExitsWith130) {
  const fs::path hw = dir_.write("lab.lua", "return { simulated = true }\n");
  Child c(dir_, {"calibrate", "--hw", hw.string(), "imu"});
  EXPECT_EQ(c.wait_at_most(std::chrono::seconds(60)), 130);
  EXPECT_NE(c.err().find("imu: not answered yes; nothing calibrated"), std::string::npos)
      << c.err();
  EXPECT_FALSE(fs::exists(dir_.path() / "lab.calibration.lua"));
}

TEST_F(CalibrateCli, UsageErrors) {
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"calibrate", "all"},
        std::vector<std::string>{"calibrate", "--hw", "hw/sim-dyad.lua", "zero"},
        std::vector<std::string>{"calibrate", "--hw", "hw/sim-dyad.lua", "--exo", "C", "all"},
        std::vector<std::string>{"calibrate", "--hw", "hw/sim-dyad.lua"}}) {
    Child c(dir_, args);
    EXPECT_EQ(c.wait_at_most(std::chrono::seconds(60)), 2) << args.back() << ": " << c.err();
  }
}

// Real exos (vcan interfaces: the refusal comes before any bus is opened) without a calibration;
// unattended, so that the terminal's check (no terminal here) lets it through to this one.
TEST_F(CalibrateCli, RunOnRealExosRefusesAMissingCalibrationWith6) {
  const fs::path hw = dir_.write(
      "lab.lua",
      "return { A = { can_interface = \"vcan0\", imu_interface = \"vcan1\" }, B = { can_interface "
      "= \"vcan2\", imu_interface = \"vcan3\" } }\n");
  Child c(dir_, {"run", "--hw", hw.string(), "--out", (dir_.path() / "s").string(),
                 "--enable-torque-unattended", "protocols/conditions/soft.lua"});
  EXPECT_EQ(c.wait_at_most(std::chrono::seconds(60)), 6);
  EXPECT_NE(c.err().find("exodyad run: no calibration of these exos"), std::string::npos)
      << c.err();
  EXPECT_NE(c.err().find("run exodyad calibrate --hw " + hw.string() + " all first"),
            std::string::npos)
      << c.err();
  EXPECT_FALSE(fs::exists(dir_.path() / "s"));
}

}  // namespace
