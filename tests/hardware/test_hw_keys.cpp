// Hardware descriptions as the engine's configuration: every key of engine::DyadConfig,
// the shipped descriptions, the key-line locator, and bad descriptions with file:line.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <map>
#include <numbers>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include "devices/bus_frames.hpp"
#include "hardware/hardware.hpp"
#include "script/script_test_support.hpp"
#include "script/table_lines.hpp"

namespace exodyad::script {
namespace {

using test::TempDir;
constexpr double kDeg = std::numbers::pi / 180;

std::map<std::string, std::string> values_of(const HardwareDescription& hw) {
  std::map<std::string, std::string> m;
  for (const HardwareValue& v : hardware_values(hw)) m[v.path] = v.value;
  return m;
}

// Whether two numbers read back the same: within 1e-12 relative (a file's decimal literal of
// 12 deg in rad and the C++ 12 * (pi / 180) differ in the last bit).
bool same_number(const std::string& x, const std::string& y) {
  char *ex = nullptr, *ey = nullptr;
  const double dx = std::strtod(x.c_str(), &ex), dy = std::strtod(y.c_str(), &ey);
  if (x.empty() || y.empty() || *ex != '\0' || *ey != '\0') return false;
  return std::abs(dx - dy) <= 1e-12 * std::max(std::abs(dx), std::abs(dy));
}

// Whether two values read back the same: a number, or words and `name=number` (a user profile)
// separated by spaces, numbers as above.
bool same_value(const std::string& x, const std::string& y) {
  if (x == y) return true;
  std::istringstream sx(x), sy(y);
  std::string wx, wy;
  for (;;) {
    const bool more_x = static_cast<bool>(sx >> wx), more_y = static_cast<bool>(sy >> wy);
    if (more_x != more_y) return false;
    if (!more_x) return true;
    if (wx == wy) continue;
    const auto ix = wx.find('='), iy = wy.find('=');
    if (ix != iy) return false;
    const std::size_t from = ix == std::string::npos ? 0 : ix + 1;
    if (wx.compare(0, from, wy, 0, from) != 0 || !same_number(wx.substr(from), wy.substr(from)))
      return false;
  }
}

// The keys whose values differ.
std::set<std::string> differences(const HardwareDescription& a, const HardwareDescription& b) {
  std::set<std::string> out;
  const auto va = values_of(a), vb = values_of(b);
  for (const auto& [path, value] : va)
    if (!same_value(vb.at(path), value)) out.insert(path);
  return out;
}

std::string load_error(const std::filesystem::path& file) {
  try {
    load_hardware(file);
  } catch (const ScriptError& e) {
    return e.what();
  }
  return "no error";
}

TEST(HardwareKeys, SimDyadLoadsToExactlyTheSimulatedDefaults) {
  test::enter_source_dir();
  const HardwareDescription hw = load_hardware("hw/sim-dyad.lua");
  const engine::DyadConfig expected = backends::simulated_dyad_defaults(hw.dyad.urdf);
  const backends::SimulatorSettings expected_simulator;
  EXPECT_EQ(std::filesystem::canonical(hw.dyad.urdf), std::filesystem::canonical("hw/x2.urdf"));
  HardwareDescription defaults = describe_dyad(expected);
  defaults.simulated = true;
  std::set<std::string> differing = differences(hw, defaults);
  // The reference trajectory beside hw/sim-dyad.lua, the default's in the installed data when
  // there is an installation (data_hw_dir): the same file, in two places.
  differing.erase("feedback_reference");
  const auto text_of = [](const std::filesystem::path& p) {
    std::ifstream in(p);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  EXPECT_EQ(text_of(hw.feedback_reference), text_of(defaults.feedback_reference));
  EXPECT_FALSE(text_of(hw.feedback_reference).empty());
  EXPECT_TRUE(differing.empty()) << ::testing::PrintToString(differing);
  // What the limits map onto, field by field (WECC's joint limits of both exos, the coupling).
  for (int i = 0; i < engine::kExos; ++i) {
    const control::JointLimits& got = hw.dyad.exo[i].wecc.limits;
    const control::JointLimits& want = expected.exo[i].wecc.limits;
    EXPECT_EQ(got.torque_max, want.torque_max);
    EXPECT_EQ(got.torque_rate_max, want.torque_rate_max);
    EXPECT_EQ(got.power_max, want.power_max);
    EXPECT_EQ(got.velocity_max, want.velocity_max);
    EXPECT_EQ(got.q_min, want.q_min);
    EXPECT_EQ(got.q_max, want.q_max);
    EXPECT_EQ(hw.dyad.exo[i].hw.can_interface, "simulated");
    EXPECT_EQ(hw.dyad.exo[i].hw.name, expected.exo[i].hw.name);
  }
  EXPECT_EQ(hw.dyad.coupling_limits.torque_limit_a, expected.coupling_limits.torque_limit_a);
  EXPECT_EQ(hw.dyad.coupling_limits.joint_k_max, expected.coupling_limits.joint_k_max);
  EXPECT_TRUE(hw.simulated);
  // The users come from the files and are the paper's users of the C++ defaults.
  EXPECT_EQ(hw.user_files[0], "hw/users/paper-a.lua");
  EXPECT_EQ(hw.user_files[1], "hw/users/paper-b.lua");
  for (const sim::UserProfileField& f : sim::user_profile_fields()) {
    EXPECT_DOUBLE_EQ(hw.simulator.users[0].*(f.member), expected_simulator.users[0].*(f.member))
        << f.name;
    EXPECT_DOUBLE_EQ(hw.simulator.users[1].*(f.member), expected_simulator.users[1].*(f.member))
        << f.name;
  }
  EXPECT_EQ(hw.feedback_reference.filename(), "normative-ankle.csv");
}

TEST(HardwareKeys, LabDyadIsTwoRealX2sOnFourChannels) {
  test::enter_source_dir();
  const HardwareDescription hw = load_hardware("hw/lab-dyad.lua");
  EXPECT_FALSE(hw.simulated);
  EXPECT_NO_THROW(hw.dyad.validate());
  const auto& a = hw.dyad.exo[0].hw;
  const auto& b = hw.dyad.exo[1].hw;
  EXPECT_EQ(a.can_interface, "can0");
  EXPECT_EQ(a.imu_interface, "can1");
  EXPECT_EQ(b.can_interface, "can2");
  EXPECT_EQ(b.imu_interface, "can3");
  // The defaults (docs/hardware.md): hips +1, knees -1 at the drive; strain scales; master 80;
  // torque trip 100 Nm (the knee's sign is the open question of docs/hardware.md).
  EXPECT_EQ(a.drives[0].sign, 1);
  EXPECT_EQ(a.drives[1].sign, -1);
  EXPECT_EQ(b.drives[3].sign, -1);
  EXPECT_DOUBLE_EQ(a.strain[1].scale, -0.1326);
  EXPECT_DOUBLE_EQ(b.strain[2].scale, 0.326);
  EXPECT_EQ(a.master_node, 80);
  EXPECT_DOUBLE_EQ(a.drive_torque_limit, 100);
  EXPECT_DOUBLE_EQ(*hw.dyad.exo[1].model.thigh_length, 0.39);
  EXPECT_EQ(a.handle.dead_man_button, 3);  // green
  EXPECT_EQ(a.handle.estop_button, 0);     // red
  EXPECT_DOUBLE_EQ(hw.dyad.exo[0].wecc.friction.velocity_threshold, 1 * kDeg);
  // 70 Nm in the file: WECC's torque bound on both exos.
  EXPECT_EQ(hw.dyad.exo[1].wecc.limits.torque_max, Vec4::Constant(70));
}

TEST(HardwareKeys, VcanDyadSharesEachExosChannelWithItsImu) {
  test::enter_source_dir();
  const HardwareDescription hw = load_hardware("hw/vcan-dyad.lua");
  EXPECT_FALSE(hw.simulated);
  EXPECT_NO_THROW(hw.dyad.validate());
  EXPECT_EQ(hw.dyad.exo[0].hw.can_interface, "vcan0");
  EXPECT_EQ(hw.dyad.exo[1].hw.can_interface, "vcan1");
  EXPECT_FALSE(hw.dyad.exo[0].hw.imu.separate_channel);
  EXPECT_FALSE(hw.dyad.exo[1].hw.imu.separate_channel);
}

// Every description we ship must pass the engine's start-up bus-load check (engine.cpp refuses a
// channel above the ceiling): a shipped file that cannot start is a broken example.
TEST(HardwareKeys, EveryShippedDescriptionFitsItsBusLoadCeiling) {
  test::enter_source_dir();
  for (const char* file : {"hw/sim-dyad.lua", "hw/lab-dyad.lua", "hw/vcan-dyad.lua"}) {
    const HardwareDescription hw = load_hardware(file);
    for (const auto& e : hw.dyad.exo) {
      const devices::BusLoad load = devices::bus_load(e.hw, hw.dyad.rate_hz, e.bitrate);
      EXPECT_LE(load.main_percent, hw.dyad.bus_load_ceiling) << file << " exo " << e.hw.name;
      EXPECT_LE(load.imu_percent, hw.dyad.bus_load_ceiling) << file << " exo " << e.hw.name;
    }
  }
}

// A simulated description of one key written with `value` (file units).
std::filesystem::path one_key(const TempDir& dir, const std::string& path,
                              const std::string& value) {
  std::string open, close;
  std::size_t start = 0;
  for (;;) {
    const auto dot = path.find('.', start);
    if (dot == std::string::npos) break;
    open += path.substr(start, dot - start) + " = { ";
    close += " }";
    start = dot + 1;
  }
  return dir.write("one.lua",
                   "return {\n  " + open + path.substr(start) + " = " + value + close + ",\n}\n");
}

// Candidate values for a number of the given kind near its default, in range.
std::vector<std::string> candidates(const FieldDoc& f, const std::string& current) {
  const double d = std::stod(current);
  std::vector<double> v;
  if (f.type == "integer") {
    // d + 40 last: the small steps of a node id land on the exo's other nodes (1-4, 9, 17-20).
    v = {d + 7, d - 7, d + 1, d - 1, d - 2, -d, d + 40};
  } else {
    v = {d * 0.9, d * 1.1, d + 0.5, d - 0.5, 0.25, 0.75};
  }
  std::vector<std::string> out;
  for (double x : v) {
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", x);
    if (std::string(b) != current) out.emplace_back(b);
  }
  return out;
}

// Every number, boolean and word key, alone: it sets the value it names and nothing else (so
// each key reaches its own field, in the unit it documents, and reads back the same).
TEST(HardwareKeys, EveryKeySetsItsOwnFieldAndNothingElse) {
  test::enter_source_dir();
  TempDir dir;
  const HardwareDescription base = load_hardware(dir.write("base.lua", "return {}\n"));
  const auto base_values = values_of(base);
  int checked = 0;
  std::vector<std::string> unchecked;
  for (const FieldDoc& f : hardware_fields()) {
    if (f.type == "table" || f.type == "string") continue;
    if (f.path.rfind("B.", 0) == 0) continue;  // the same keys as A
    // Not alone: `simulated` needs interfaces (SimulatedIsTheDefault...), a quaternion's
    // components keep it a unit (UnitsAreConvertedToSi).
    if (f.path == "simulated" || f.path.find("backpack_in_imu.") != std::string::npos) continue;
    const auto it = base_values.find(f.path);
    if (it == base_values.end() || it->second == "absent") continue;  // optional tables
    std::vector<std::string> tries;
    if (f.type == "boolean") {
      tries = {it->second == "true" ? "false" : "true"};
    } else if (f.type == "number" || f.type == "integer") {
      tries = candidates(f, it->second);
    } else {  // a choice: "a" | "b" | ...
      static const std::regex word("\"([^\"]*)\"");
      for (auto w = std::sregex_iterator(f.type.begin(), f.type.end(), word);
           w != std::sregex_iterator(); ++w)
        if ((*w)[0].str() != f.default_value) tries.push_back((*w)[0].str());
    }
    bool done = false;
    for (const std::string& value : tries) {
      HardwareDescription hw;
      try {
        hw = load_hardware(one_key(dir, f.path, value));
      } catch (const ScriptError&) {
        continue;  // refused by a check across keys (e.g. contact_off below contact_on)
      }
      const std::set<std::string> changed = differences(hw, base);
      EXPECT_EQ(changed, std::set<std::string>{f.path}) << f.path << " = " << value;
      if (f.type == "number" || f.type == "integer") {
        const double got = std::stod(values_of(hw).at(f.path));
        EXPECT_NEAR(got, std::stod(value), 1e-9 * std::max(1.0, std::abs(got))) << f.path;
      }
      done = true;
      break;
    }
    if (done) {
      ++checked;
    } else {
      unchecked.push_back(f.path);
    }
  }
  EXPECT_TRUE(unchecked.empty()) << "no value accepted for " << unchecked.size() << " keys, e.g. "
                                 << (unchecked.empty() ? "" : unchecked[0]);
  EXPECT_GT(checked, 200);
}

TEST(HardwareKeys, ExoBsKeysSetExoBOnly) {
  test::enter_source_dir();
  TempDir dir;
  const HardwareDescription hw =
      load_hardware(dir.write("b.lua",
                              "return { B = { drives = { left_knee = { offset_counts = 1200 } },\n"
                              "               estimator = { imu = { pitch_offset = 2 } } } }\n"));
  EXPECT_EQ(hw.dyad.exo[1].hw.drives[1].offset_counts, 1200);
  EXPECT_EQ(hw.dyad.exo[0].hw.drives[1].offset_counts, 0);
  EXPECT_DOUBLE_EQ(hw.dyad.exo[1].estimator.imu.pitch_offset, 2 * kDeg);
  EXPECT_DOUBLE_EQ(hw.dyad.exo[0].estimator.imu.pitch_offset, 0);
}

TEST(HardwareKeys, UnitsAreConvertedToSi) {
  test::enter_source_dir();
  TempDir dir;
  const HardwareDescription hw = load_hardware(dir.write(
      "u.lua",
      "return {\n"
      "  limits = { velocity = { knee = 120 } },\n"
      "  A = { wecc = { friction = { velocity_threshold = 2 } } },\n"
      "  simulator = { A = { belt_speed = 1.8, stop_max = { left_hip = 90 } } },\n"
      "  B = { estimator = { imu = { backpack_in_imu = { w = 0.6, x = 0, y = 0.8, z = 0 } } } },\n"
      "}\n"));
  const Eigen::Quaterniond& q = hw.dyad.exo[1].estimator.imu.backpack_in_imu;
  EXPECT_DOUBLE_EQ(q.w(), 0.6);
  EXPECT_DOUBLE_EQ(q.y(), 0.8);
  EXPECT_DOUBLE_EQ(hw.dyad.exo[0].estimator.imu.backpack_in_imu.w(), 1);
  EXPECT_DOUBLE_EQ(hw.dyad.exo[1].wecc.limits.velocity_max[1], 120 * kDeg);
  EXPECT_DOUBLE_EQ(hw.dyad.exo[1].wecc.limits.velocity_max[3], 120 * kDeg);
  EXPECT_DOUBLE_EQ(hw.dyad.exo[0].wecc.friction.velocity_threshold, 2 * kDeg);
  EXPECT_DOUBLE_EQ(hw.simulator.plant[0].belt_speed, 0.5);  // 1.8 km/h
  EXPECT_DOUBLE_EQ(hw.simulator.plant[0].stop_max[0], 90 * kDeg);
}

TEST(HardwareKeys, SimulatedIsTheDefaultUntilAnExoNamesAnInterface) {
  test::enter_source_dir();
  TempDir dir;
  EXPECT_TRUE(load_hardware(dir.write("s.lua", "return {}\n")).simulated);
  const HardwareDescription real = load_hardware(
      dir.write("r.lua",
                "return { A = { can_interface = 'can0', imu_interface = 'can1' },\n"
                "         B = { can_interface = 'can2', imu = { separate_channel = false } } }\n"));
  EXPECT_FALSE(real.simulated);
  EXPECT_EQ(real.dyad.exo[1].hw.can_interface, "can2");
}

TEST(HardwareKeys, SimulatedVariantKeepsEverythingButTheInterfaces) {
  test::enter_source_dir();
  const HardwareDescription lab = load_hardware("hw/lab-dyad.lua");
  const HardwareDescription sim = simulated_variant(lab);
  EXPECT_TRUE(sim.simulated);
  EXPECT_NO_THROW(sim.dyad.validate());
  EXPECT_EQ(differences(sim, lab),
            (std::set<std::string>{"simulated", "A.can_interface", "A.imu_interface",
                                   "B.can_interface", "B.imu_interface"}));
}

// ---------------------------------------------------------------- bad descriptions

struct Bad {
  const char* name;
  const char* text;
  const char* message;  // after the file's name
};

TEST(HardwareKeys, BadDescriptionsNameFileLineAndReason) {
  test::enter_source_dir();
  TempDir dir;
  dir.write("users/a.lua", "return { mass = 80 }\n");
  const Bad cases[] = {
      {"unknown_key", "return {\n  A = {\n    drives = { left_knee = { sing = -1 } },\n  },\n}\n",
       ":3: A.drives.left_knee: unknown key 'sing' (did you mean 'sign'?)"},
      {"unknown_top", "return {\n  rate = 333,\n}\n",
       ":2: unknown key 'rate' in hardware description (did you mean 'rate_hz'?)"},
      {"wrong_type", "return {\n  A = { bitrate = 1000000 },\n  B = { bitrate = 'fast' },\n}\n",
       ":3: B.bitrate: expected an integer (bit/s), got string \"fast\""},
      {"out_of_range", "return {\n  rate_hz = 5,\n}\n",
       ":2: rate_hz: 5 Hz is out of range: must be (10, 1000] Hz"},
      {"not_integer", "return {\n  A = { master_node = 80.5 },\n}\n",
       ":2: A.master_node: expected an integer, got 80.5"},
      {"bad_word", "return {\n  A = {\n    handle = { dead_man_button = 'gren' },\n  },\n}\n",
       ":3: A.handle.dead_man_button: unknown value \"gren\" (did you mean \"green\"?); one of "
       "\"none\" | \"red\" | \"blue\" | \"yellow\" | \"green\""},
      {"duplicate_node",
       "return {\n  B = {\n    drive_nodes = { left_knee = 2 },\n"
       "    strain_nodes = { left_knee = 2 },\n  },\n}\n",
       ":4: B.strain_nodes.left_knee: node id 2 is used twice (also B.drive_nodes.left_knee): "
       "every node on an exo's bus needs its own id"},
      {"urdf_missing", "return {\n  name = 'x',\n  urdf = 'nothere.urdf',\n}\n",
       ":3: urdf: no such URDF file 'nothere.urdf' (looked for "},
      {"user_missing",
       "return {\n  simulator = {\n    B = { user = 'users/nobody.lua' },\n  },\n}\n",
       ":3: simulator.B.user: no such user profile file 'users/nobody.lua' (looked for "},
      {"interface_missing",
       "return {\n  A = { can_interface = 'can0', imu_interface = 'can1' },\n"
       "  B = { imu = { present = false } },\n}\n",
       ":3: B.can_interface: missing: a dyad of real exos needs each exo's CAN interface"},
      {"interface_twice",
       "return {\n  A = { can_interface = 'can0', imu_interface = 'can1' },\n"
       "  B = { can_interface = 'can1', imu_interface = 'can3' },\n}\n",
       ":3: dyad: exo B: can_interface: interface 'can1' is used twice"},
      {"validate_heartbeat",
       "return {\n  A = {\n    heartbeat = { master_period_ms = 50, drive_consumer_ms = 40 },\n"
       "  },\n}\n",
       ":3: dyad: exo A: X2 'A': heartbeat.drive_consumer_ms: must exceed "
       "heartbeat.master_period_ms (or be 0) (got 40)"},
      {"simulated_with_interface",
       "return {\n  simulated = true,\n  A = { can_interface = 'can0' },\n}\n",
       ":3: dyad: exo A: can_interface: the dyad is simulated, so every interface must be "
       "\"simulated\" (got 'can0')"},
      {"segment_incomplete", "return {\n  A = { model = { thigh = { mass = 3 } } },\n}\n",
       ":2: A.model.thigh.com_along: missing (required key)"},
      {"bad_user_file", "return {\n  simulator = { A = { user = 'users/a.lua' } },\n}\n", ""},
  };
  for (const Bad& c : cases) {
    const auto file = dir.write(std::string(c.name) + ".lua", c.text);
    const std::string msg = load_error(file);
    const std::string expected = file.string() + c.message;
    if (std::string(c.name) == "bad_user_file") {
      EXPECT_EQ(msg, "no error") << "a valid user file loads";
      continue;
    }
    EXPECT_EQ(msg.substr(0, expected.size()), expected) << c.name << ":\n" << msg;
  }
  const std::string missing = load_error(dir.path() / "nope.lua");
  EXPECT_EQ(missing, (dir.path() / "nope.lua").string() +
                         ": cannot read the hardware description: No such file or directory");
}

TEST(HardwareKeys, AnErrorInAUsersFileNamesThatFile) {
  test::enter_source_dir();
  TempDir dir;
  dir.write("users/bad.lua", "return {\n  mass = 'heavy',\n}\n");
  const auto file =
      dir.write("hw.lua", "return { simulator = { A = { user = 'users/bad.lua' } } }\n");
  EXPECT_EQ(load_error(file), (dir.path() / "users/bad.lua").string() +
                                  ":2: mass: expected a number (kg), got string \"heavy\"");
}

// ---------------------------------------------------------------- safety of real exos

// A description of two real exos: A's keys on line 2 (after its interfaces), B's on line 3, then
// `rest` from line 4.
std::string real_dyad(const std::string& a, const std::string& b, const std::string& rest) {
  return "return {\n  A = { can_interface = 'can0', imu_interface = 'can1', " + a + " },\n" +
         "  B = { can_interface = 'can2', imu_interface = 'can3', " + b + " },\n" + rest + "}\n";
}

struct BadReal {
  const char* name;
  const char* a;
  const char* b;
  const char* rest;
  const char* message;  // after the file's name
};

// What `check` and `run` were told nothing about: every way a description switched a safety
// check off on real exos is refused at load, with its line, until an override names it.
TEST(HardwareKeys, RealExosRefuseSafetyChecksSwitchedOffSilently) {
  test::enter_source_dir();
  TempDir dir;
  const BadReal cases[] = {
      {"margin", "", "", "  supervisor = { torque_margin = 1e12 },\n",
       ":4: dyad: supervisor.torque_margin: 1e+12 is beyond what real exos keep (at most 1): a "
       "drive's measured torque may pass twice limits.motor_torque before torque_limit trips; "
       "to run anyway, override it with a reason: overrides = { [\"supervisor.torque_margin\"] "
       "= \"why\" } (exodyad-safety(7))"},
      {"velocity_margin", "", "", "  supervisor = {\n    velocity_margin = 1e12,\n  },\n",
       ":5: dyad: supervisor.velocity_margin: 1e+12 is beyond what real exos keep (at most 2)"},
      {"no_handle", "handle = { present = false }", "", "",
       ":2: dyad: exo A: handle.present: false is beyond what real exos keep (true): without the "
       "handle node there is no dead-man switch and no e-stop"},
      {"no_dead_man", "", "handle = { dead_man_button = 'none' }", "",
       ":3: dyad: exo B: handle.dead_man_button: \"none\" is beyond what real exos keep (a "
       "button): \"none\" leaves the exo without a dead-man switch"},
      {"no_estop", "handle = { estop_button = 'none' }", "", "",
       ":2: dyad: exo A: handle.estop_button: \"none\" is beyond"},
      {"drive_consumer_off", "", "heartbeat = { drive_consumer_ms = 0 }", "",
       ":3: dyad: exo B: heartbeat.drive_consumer_ms: 0 ms is beyond what real exos keep (1 to "
       "500 ms, not 0 (off)): the drives would keep their torque"},
      {"above_trip", "", "", "  limits = {\n    motor_torque = { hip = 120 },\n  },\n",
       ":5: dyad: limits.motor_torque.hip: 120 Nm is above exo A's drive_torque_limit 100 Nm, the "
       "torque its drives are set to trip at (0x6072)"},
      {"ipopt", "", "wecc = { solver = 'ipopt' }", "",
       ":3: dyad: exo B: wecc.solver: \"ipopt\" cannot run the loop in real time: it allocates, "
       "takes a process-wide lock and needs 1.8 ms median"},
      {"override_typo", "", "", "  overrides = {\n    ['A.handle.presnt'] = 'bench exo',\n  },\n",
       ":5: overrides.A.handle.presnt: 'A.handle.presnt' is not a bound of real exos that can be "
       "overridden (did you mean 'A.handle.present'?); exodyad-safety(7) lists them"},
      {"override_stale", "imu = { present = false }", "",
       "  overrides = {\n    ['A.imu.present'] = 'no IMU',\n"
       "    ['supervisor.tilt_max'] = 'wide',\n  },\n",
       ":6: dyad: overrides.supervisor.tilt_max: overrides nothing: supervisor.tilt_max keeps its "
       "bound; remove the override"},
      {"override_reason", "", "", "  overrides = { ['A.imu.present'] = true },\n",
       ":4: overrides.A.imu.present: expected a string, got boolean true"},
      {"override_blank", "imu = { present = false }", "",
       "  overrides = { ['A.imu.present'] = ' ' },\n",
       ":4: dyad: overrides.A.imu.present: give the reason for the override (a non-blank string)"},
  };
  for (const BadReal& c : cases) {
    const auto file = dir.write(std::string(c.name) + ".lua", real_dyad(c.a, c.b, c.rest));
    const std::string expected = file.string() + c.message;
    const std::string msg = load_error(file);
    EXPECT_EQ(msg.substr(0, expected.size()), expected) << c.name << ":\n" << msg;
  }
}

TEST(HardwareKeys, AnOverrideNamesTheBoundAndItsReasonAndTheRealDyadLoads) {
  test::enter_source_dir();
  TempDir dir;
  const auto file = dir.write(
      "bench.lua",
      real_dyad("handle = { present = false }, heartbeat = { drive_consumer_ms = 0 }", "",
                "  supervisor = { torque_margin = 1e12 },\n"
                "  overrides = {\n"
                "    ['supervisor.torque_margin'] = 'the torque sensing of this bench is off',\n"
                "    ['A.heartbeat.drive_consumer_ms'] = 'firmware 1.2 has no 0x1016',\n"
                "    ['A.handle.present'] = 'bench exo: the e-stop is on the PC',\n"
                "  },\n"));
  const HardwareDescription hw = load_hardware(file);
  EXPECT_FALSE(hw.simulated);
  const std::vector<engine::SafetyOverride>& o = hw.dyad.safety_overrides;
  ASSERT_EQ(o.size(), 3u);  // sorted by key: Lua's table order is not the file's
  EXPECT_EQ(o[0].key, "A.handle.present");
  EXPECT_EQ(o[0].reason, "bench exo: the e-stop is on the PC");
  EXPECT_EQ(o[1].key, "A.heartbeat.drive_consumer_ms");
  EXPECT_EQ(o[2].key, "supervisor.torque_margin");
  EXPECT_EQ(values_of(hw).at("overrides"),
            "A.handle.present=bench exo: the e-stop is on the PC; A.heartbeat.drive_consumer_ms="
            "firmware 1.2 has no 0x1016; supervisor.torque_margin=the torque sensing of this "
            "bench is off");
  // Taking one override away brings its refusal back.
  const auto fewer = dir.write(
      "fewer.lua",
      real_dyad("handle = { present = false }, heartbeat = { drive_consumer_ms = 0 }", "",
                "  supervisor = { torque_margin = 1e12 },\n"
                "  overrides = {\n"
                "    ['supervisor.torque_margin'] = 'the torque sensing of this bench is off',\n"
                "    ['A.handle.present'] = 'bench exo: the e-stop is on the PC',\n"
                "  },\n"));
  EXPECT_NE(load_error(fewer).find(":2: dyad: exo A: heartbeat.drive_consumer_ms: 0 ms is beyond"),
            std::string::npos)
      << load_error(fewer);
}

// The simulated dyad keeps no real-exo bound, and may run Ipopt on the stepped clock; the
// real-time loop refuses Ipopt with the key's line.
TEST(HardwareKeys, TheSimulatedDyadMayWidenBoundsAndRunIpoptOnTheSteppedClock) {
  test::enter_source_dir();
  TempDir dir;
  const auto file = dir.write("sim.lua",
                              "return {\n  supervisor = { torque_margin = 1e12 },\n"
                              "  A = {\n    wecc = { solver = 'ipopt' },\n  },\n}\n");
  const HardwareDescription hw = load_hardware(file);
  EXPECT_TRUE(hw.simulated);
  EXPECT_EQ(hw.dyad.exo[0].wecc.solver, control::SolverKind::kIpopt);
  try {
    validate_for_real_time(hw);
    ADD_FAILURE() << "ipopt accepted for the real-time loop";
  } catch (const ScriptError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(file.string() +
                                              ":4: dyad: exo A: wecc.solver: \"ipopt\" cannot run "
                                              "the loop in real time",
                                          0),
              0u)
        << e.what();
  }
  EXPECT_NO_THROW(validate_for_real_time(load_hardware("hw/sim-dyad.lua")));
}

// ---------------------------------------------------------------- key lines

TEST(TableLines, FindsKeysByTheirWholePath) {
  const TableLines t = TableLines::scan(
      "-- a comment with { braces } and a = 1\n"
      "local s = \"}{\"\n"
      "return {\n"
      "  A = { drives = { left_knee = { sign = -1 } } },\n"
      "  B = {\n"
      "    drives = {\n"
      "      left_knee = { sign = 1 },  --[[ } ]]\n"
      "    },\n"
      "    list = { 10, { x = 2 } },\n"
      "    [\"quoted\"] = 3,\n"
      "  },\n"
      "}\n");
  EXPECT_EQ(t.line_of("A.drives.left_knee.sign"), 4);
  EXPECT_EQ(t.line_of("B.drives.left_knee.sign"), 7);
  EXPECT_EQ(t.line_of("B.drives"), 6);
  EXPECT_EQ(t.line_of("B.list[2].x"), 9);
  EXPECT_EQ(t.line_of("B.quoted"), 10);
  EXPECT_EQ(t.line_of("B.missing"), 0);          // B is written as a table: the key is absent
  EXPECT_EQ(t.line_of("A.drives.left_hip"), 0);  // not written
}

TEST(TableLines, TablesBuiltInLocalsAreFoundByTheirUniqueTail) {
  const TableLines t = TableLines::scan(
      "local common = {\n"
      "  heartbeat = { master_period_ms = 50 },\n"
      "  bitrate = 1000000,\n"
      "}\n"
      "local function x2(can) return { can_interface = can, imu = { present = true } } end\n"
      "return { A = common, B = x2('can2') }\n");
  EXPECT_EQ(t.line_of("A.heartbeat.master_period_ms"), 2);
  EXPECT_EQ(t.line_of("B.imu.present"), 5);
  EXPECT_EQ(t.line_of("A"), 6);
}

}  // namespace
}  // namespace exodyad::script
