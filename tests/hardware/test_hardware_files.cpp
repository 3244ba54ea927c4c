// A hardware description's files, all checked when it loads (so `check` refuses what a run would
// refuse later, after its session folder exists): the description itself, its URDF, reference
// trajectory and user profiles, interface names, and what start-up would refuse.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <string>
#include <vector>

#include "hardware/hardware.hpp"
#include "script/script_test_support.hpp"

namespace exodyad::script {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

std::string hw_error(const fs::path& file) {
  try {
    load_hardware(file);
  } catch (const ScriptError& e) {
    return e.what();
  }
  return "no error";
}

#define EXPECT_STARTS(text, prefix) \
  EXPECT_EQ((text).substr(0, std::string(prefix).size()), std::string(prefix)) << (text)

TEST(HardwareFiles, AFolderOrAFifoAsTheDescriptionIsRefused) {
  TempDir dir;
  fs::create_directories(dir.path() / "hw.lua");
  EXPECT_STARTS(hw_error(dir.path() / "hw.lua"),
                (dir.path() / "hw.lua").string() + ": is a folder; give the hardware description");
  const fs::path fifo = dir.path() / "fifo.lua";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_STARTS(hw_error(fifo), fifo.string() + ": is not a regular file");
}

TEST(HardwareFiles, AUrdfTheModelRefusesIsRefusedWithTheDescription) {
  test::enter_source_dir();
  TempDir dir;
  std::string deep = "<robot name='x2'>";
  for (int i = 0; i < 100000; ++i) deep += "<link>";
  dir.write("deep.urdf", deep);
  const fs::path hw = dir.write("hw.lua", "return {\n  urdf = 'deep.urdf',\n}\n");
  EXPECT_STARTS(hw_error(hw), hw.string() + ":2: urdf: " + (dir.path() / "deep.urdf").string() +
                                  ": robot: elements nested more than 32 deep");
  const fs::path plant = dir.write(
      "plant.lua", "return {\n  simulator = {\n    B = { urdf = 'deep.urdf' },\n  },\n}\n");
  EXPECT_STARTS(hw_error(plant), plant.string() + ":3: simulator.B.urdf: " +
                                     (dir.path() / "deep.urdf").string() + ": robot: elements");
  // A well-formed URDF of another robot, and one as a FIFO.
  dir.write("other.urdf", "<robot name='r'><link name='base'/></robot>\n");
  const fs::path other = dir.write("other.lua", "return {\n  urdf = 'other.urdf',\n}\n");
  EXPECT_STARTS(hw_error(other), other.string() + ":2: urdf: ");
  EXPECT_NE(hw_error(other).find("not part of the X2 model"), std::string::npos);
  ASSERT_EQ(::mkfifo((dir.path() / "fifo.urdf").c_str(), 0600), 0);
  const fs::path fifo = dir.write("fifo.lua", "return {\n  urdf = 'fifo.urdf',\n}\n");
  EXPECT_STARTS(hw_error(fifo), fifo.string() + ":2: urdf: 'fifo.urdf' is not a regular file");
}

TEST(HardwareFiles, ABadReferenceTrajectoryIsRefusedWithTheDescription) {
  test::enter_source_dir();
  TempDir dir;
  dir.write("ref.csv", "phase,x,y\n0,0.1,oops\n");
  const fs::path hw = dir.write("hw.lua", "return {\n  feedback_reference = 'ref.csv',\n}\n");
  EXPECT_STARTS(hw_error(hw), hw.string() + ":2: feedback_reference: " +
                                  (dir.path() / "ref.csv").string() + ":2: y: not a number");
}

TEST(HardwareFiles, AUserProfileOutsideTheDescriptionsFolderIsNeitherReadNorShown) {
  test::enter_source_dir();
  TempDir dir, elsewhere;
  const fs::path secret =
      elsewhere.write("secret.lua", "root:x:0:0:the content of a file that is not a profile\n");
  const fs::path hw = dir.write(
      "hw.lua", "return {\n  simulator = { A = { user = '" + secret.string() + "' } },\n}\n");
  const std::string e = hw_error(hw);
  EXPECT_STARTS(e, hw.string() + ":2: simulator.A.user: '" + secret.string() +
                       "' is outside the description's folder");
  EXPECT_EQ(e.find("root"), std::string::npos) << e;
  // Nor through ".." or a symbolic link inside the folder.
  fs::create_symlink(elsewhere.path(), dir.path() / "users");
  const fs::path linked = dir.write(
      "linked.lua", "return {\n  simulator = { B = { user = 'users/secret.lua' } },\n}\n");
  EXPECT_STARTS(hw_error(linked), linked.string() +
                                      ":2: simulator.B.user: 'users/secret.lua' is "
                                      "outside the description's folder");
}

TEST(HardwareFiles, InterfaceNamesAreLinuxInterfaceNames) {
  test::enter_source_dir();
  TempDir dir;
  const auto real = [&](const std::string& a) {
    return dir.write("hw.lua",
                     "return {\n  A = { can_interface = '" + a +
                         "', imu_interface = 'can1' },\n"
                         "  B = { can_interface = 'can2', imu_interface = 'can3' },\n}\n");
  };
  for (const std::string& bad :
       std::vector<std::string>{"can0;reboot", "can0 $(id)", std::string(31, 'c'), "..", "a/b"}) {
    const fs::path hw = real(bad);
    EXPECT_STARTS(hw_error(hw), hw.string() + ":2: A.can_interface: \"" + bad +
                                    "\" is not a network interface name: 1 to 15 letters, "
                                    "digits, '_', '-' or '.'");
  }
  EXPECT_EQ(hw_error(real(std::string(15, 'c'))), "no error");
  EXPECT_EQ(hw_error(real("vcan-a.0")), "no error");
}

TEST(HardwareFiles, ATooSmallGearRatioIsNamedAsSuch) {
  test::enter_source_dir();
  TempDir dir;
  const fs::path hw =
      dir.write("hw.lua",
                "return {\n  A = {\n    drives = {\n      left_hip = { gear_ratio = 0.01 },\n"
                "    },\n  },\n}\n");
  const std::string e = hw_error(hw);
  EXPECT_STARTS(e, hw.string() +
                       ":4: A.drives.left_hip.gear_ratio: the drive can command at "
                       "most 32767 torque units (0x6071) = 0.104527 Nm at the joint, "
                       "below limits.motor_torque.hip");
  EXPECT_NE(e.find("motor_rated_torque 0.319 Nm x gear_ratio 0.01 / 1000"), std::string::npos) << e;
  // A drive torque limit too large for a sound mapping is the limit's fault.
  const fs::path limit =
      dir.write("limit.lua", "return {\n  A = { drive_torque_limit = 5000 },\n}\n");
  EXPECT_STARTS(hw_error(limit), limit.string() +
                                     ":2: A.drive_torque_limit: drive_torque_limit "
                                     "5000 Nm is 127951 torque units at left_hip, "
                                     "more than the drive's 65535 (0x6072)");
}

TEST(HardwareFiles, ABusLoadStartUpWouldRefuseIsRefusedWithTheDescription) {
  test::enter_source_dir();
  TempDir dir;
  const fs::path hw =
      dir.write("hw.lua", "return {\n  rate_hz = 1000,\n  A = { bitrate = 125000 },\n}\n");
  const HardwareDescription loaded = load_hardware(hw);  // it loads, to be changed further
  try {
    check_startable(loaded);
    ADD_FAILURE() << "start-up would refuse it";
  } catch (const ScriptError& e) {
    EXPECT_STARTS(std::string(e.what()),
                  hw.string() + ": bus_load_ceiling: exo A's main channel would carry ");
  }
  for (const char* shipped : {"hw/sim-dyad.lua", "hw/lab-dyad.lua", "hw/vcan-dyad.lua"})
    EXPECT_NO_THROW(check_startable(load_hardware(shipped))) << shipped;
}

}  // namespace
}  // namespace exodyad::script
