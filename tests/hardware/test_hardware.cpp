// Hardware descriptions: the loader skeleton (name, description, limits) on temporary files.
#include <gtest/gtest.h>

#include <numbers>

#include "hardware/hardware.hpp"
#include "script/script_test_support.hpp"

namespace exodyad::script {
namespace {

using test::TempDir;

std::string load_error(const TempDir& dir, const std::string& text) {
  const auto file = dir.write("hw.lua", text);
  try {
    load_hardware(file);
  } catch (const ScriptError& e) {
    const std::string prefix = file.string();
    const std::string msg = e.what();
    return msg.rfind(prefix, 0) == 0 ? msg.substr(prefix.size()) : "(elsewhere) " + msg;
  }
  return "no error";
}

TEST(Hardware, LoadsLimitsInFileUnitsAndIncludesFromItsFolder) {
  TempDir dir;
  dir.write("limits/careful.lua", "return { hip = 30, knee = 25 }\n");
  const auto file = dir.write("lab.lua",
                              "local torque = include('limits/careful.lua')\n"
                              "return {\n"
                              "  name = 'lab dyad',\n"
                              "  limits = {\n"
                              "    motor_torque = torque,\n"
                              "    rom = { hip = { min = -20, max = 100 } },\n"
                              "    coupling = { joint_K_max = 80 },\n"
                              "  },\n"
                              "}\n");
  const HardwareDescription hw = load_hardware(file);
  EXPECT_EQ(hw.name, "lab dyad");
  EXPECT_EQ(hw.file, file.string());
  EXPECT_EQ(hw.limits.motor_torque, (Vec4() << 30, 25, 30, 25).finished());
  EXPECT_DOUBLE_EQ(hw.limits.position_min[0], -20 * std::numbers::pi / 180);
  EXPECT_DOUBLE_EQ(hw.limits.position_max[2], 100 * std::numbers::pi / 180);
  EXPECT_DOUBLE_EQ(hw.limits.coupling.joint_k_max, 80);
  // Absent keys keep the engine's defaults: WECC's joint limits.
  EXPECT_DOUBLE_EQ(hw.limits.velocity[0], control::JointLimits{}.velocity_max[0]);
}

// This test is a binary of the build tree: its shipped data is its own source tree's hw/, also
// where another version is installed (PREFIX/share/exodyad/hw, which scripts/setup creates).
TEST(Hardware, ABuildTreesBinaryUsesItsSourceTreesData) {
  EXPECT_EQ(data_hw_dir(), std::filesystem::path(EXODYAD_SOURCE_DIR) / "hw");
}

TEST(Hardware, NameDefaultsToTheFilesStem) {
  TempDir dir;
  EXPECT_EQ(load_hardware(dir.write("sim-dyad.lua", "return {}\n")).name, "sim-dyad");
}

TEST(Hardware, ErrorsNameTheKeyAndItsLine) {
  TempDir dir;
  EXPECT_EQ(load_error(dir, "return {\n  name = 'x',\n  limts = {},\n}\n"),
            ":3: unknown key 'limts' in hardware description (did you mean 'limits'?)");
  EXPECT_EQ(
      load_error(dir, "return {\n  limits = {\n    motor_torque = { hip = '70' },\n  },\n}\n"),
      ":3: limits.motor_torque.hip: expected a number (Nm), got string \"70\"");
  EXPECT_EQ(load_error(dir, "return {\n  limits = { velocity = { knee = -1 } },\n}\n"),
            ":2: limits.velocity.knee: -1 deg/s is out of range: must be (0, 2000] deg/s");
  // A leaf name written twice: the whole key path tells which one.
  EXPECT_EQ(load_error(dir,
                       "return { limits = { power = { hip = 1 },\n"
                       "  motor_torque = { hip = 'a' } } }\n"),
            ":2: limits.motor_torque.hip: expected a number (Nm), got string \"a\"");
  EXPECT_EQ(
      load_error(dir, "return {\n  limits = { rom = { knee = { min = 90, max = 80 } } },\n}\n"),
      ":2: limits.rom.knee: min 90 deg must be below max 80 deg");
  EXPECT_EQ(load_error(dir, "return 42\n"),
            ": expected a table { key = value, ... }, got number 42");
  EXPECT_EQ(load_error(dir, "local x = \n"), ":2: unexpected symbol near <eof>");
  EXPECT_EQ(load_error(dir, "return { name = os.getenv('HOME') }\n"),
            ":1: no os library in protocols (use now() for the engine's clock; os.execute and "
            "os.exit are forbidden)");
}

TEST(Hardware, TheSchemaListsTheLimitKeys) {
  bool velocity = false, rom = false;
  for (const auto& f : hardware_fields()) {
    velocity = velocity || f.path == "limits.velocity.knee";
    rom = rom || (f.path == "limits.rom.hip.min" && f.default_value == "-40 deg");
  }
  EXPECT_TRUE(velocity);
  EXPECT_TRUE(rom);
}

}  // namespace
}  // namespace exodyad::script
