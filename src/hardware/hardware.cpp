#include "hardware/hardware.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <limits>
#include <regex>
#include <set>
#include <stdexcept>
#include <system_error>

#include "backends/socketcan_backend.hpp"
#include "devices/bus_frames.hpp"
#include "display/reference_trajectory.hpp"
#include "hardware/calibration.hpp"
#include "hardware/hardware_registrar.hpp"
#include "hardware/user_profiles.hpp"
#include "model/model.hpp"
#include "script/errors.hpp"
#include "script/input_file.hpp"
#include "script/lua_api.hpp"
#include "script/returned_table.hpp"
#include "script/suggest.hpp"
#include "script/table_lines.hpp"
#include "version.hpp"

namespace exodyad::script {
namespace fs = std::filesystem;
namespace {

const char* const kJointKeys[] = {"left_hip", "left_knee", "right_hip", "right_knee"};
const char* const kFootKeys[] = {"left", "right"};

// Raw t[key] of the table at idx pushed; returns its Lua type (LUA_TNIL if idx is no table).
int push_raw(lua_State* L, int idx, const char* key) {
  idx = lua_absindex(L, idx);
  if (lua_type(L, idx) != LUA_TTABLE) {
    lua_pushnil(L);
    return LUA_TNIL;
  }
  lua_pushstring(L, key);
  return lua_rawget(L, idx);
}

// The string at t.a.b.c, if it is one.
std::optional<std::string> raw_string(lua_State* L, int idx,
                                      std::initializer_list<const char*> path) {
  const int top = lua_gettop(L);
  lua_pushvalue(L, idx);
  for (const char* k : path) {
    push_raw(L, -1, k);
    lua_remove(L, -2);
  }
  std::optional<std::string> out;
  if (lua_type(L, -1) == LUA_TSTRING) out = lua_tostring(L, -1);
  lua_settop(L, top);
  return out;
}

bool raw_present(lua_State* L, int idx, std::initializer_list<const char*> path) {
  const int top = lua_gettop(L);
  lua_pushvalue(L, idx);
  for (const char* k : path) {
    push_raw(L, -1, k);
    lua_remove(L, -2);
  }
  const bool present = !lua_isnil(L, -1);
  lua_settop(L, top);
  return present;
}

// Whether the description is of the simulated dyad: `simulated` if given, else true unless an
// exo names a CAN interface.
bool peek_simulated(lua_State* L, int idx) {
  const int top = lua_gettop(L);
  const int t = push_raw(L, idx, "simulated");
  const bool given = t == LUA_TBOOLEAN;
  const bool value = given && lua_toboolean(L, -1);
  lua_settop(L, top);
  if (given) return value;
  for (const char* exo : {"A", "B"})
    for (const char* key : {"can_interface", "imu_interface"})
      if (raw_present(L, idx, {exo, key})) return false;
  return true;
}

class Locator {
 public:
  Locator(std::string file, const std::string& text)
      : file_(std::move(file)), lines_(TableLines::scan(text)) {}

  std::string where(const std::string& path) const {
    const int line = path.empty() ? 0 : lines_.line_of(path);
    return line > 0 ? file_ + ":" + std::to_string(line) : file_;
  }
  // The first of the paths written in the file.
  std::string where_any(std::initializer_list<std::string> paths) const {
    for (const std::string& p : paths)
      if (lines_.line_of(p) > 0) return where(p);
    return file_;
  }
  // About a key (written or not: then the nearest enclosing key's line).
  [[noreturn]] void fail(const std::string& path, const std::string& reason) const {
    ScriptError e(where_nearest(path), path.empty() ? reason : path + ": " + reason);
    e.key = path;
    throw e;
  }
  // The nearest enclosing key written in the file ("A.heartbeat.drive_consumer_ms", then
  // "A.heartbeat", then "A"). An override's key is a whole key path written as one ["..."].
  std::string where_nearest(std::string path) const {
    static const std::string kOverrides = "overrides.";
    if (path.rfind(kOverrides, 0) == 0)
      for (const TableLines::Key& k : lines_.keys())
        if (k.in_return && k.chain.size() == 2 && k.chain[0] == "overrides" &&
            k.chain[1] == path.substr(kOverrides.size()))
          return file_ + ":" + std::to_string(k.line);
    for (;;) {
      if (path.empty()) return file_;
      if (lines_.line_of(path) > 0) return where(path);
      const auto dot = path.rfind('.');
      if (dot == std::string::npos) return file_;
      path.resize(dot);
    }
  }
  const std::string& file() const { return file_; }

 private:
  std::string file_;
  TableLines lines_;
};

// A file named by the description: relative to its folder; must be a regular file.
fs::path resolve_given(const fs::path& dir, const std::string& value, const Locator& at,
                       const std::string& key, const char* what) {
  if (value.empty()) at.fail(key, std::string("empty: name the ") + what + " file");
  const fs::path p = fs::path(value).is_absolute() ? fs::path(value) : dir / value;
  std::error_code ec;
  const fs::file_status st = fs::status(p, ec);
  if (!fs::exists(st))
    at.fail(key, std::string("no such ") + what + " file '" + value + "' (looked for " +
                     Sandbox::display_name(p) + ")");
  if (!fs::is_regular_file(st))
    at.fail(key, "'" + value + "' is not a regular file (a folder, a FIFO or a device); name the " +
                     what + " file");
  return p.lexically_normal();
}

// A Lua file the description runs (a simulated user): inside the description's folder by real
// paths, as include() is, so a description cannot read (and show in a message) a file elsewhere.
fs::path resolve_confined(const fs::path& dir, const std::string& value, const Locator& at,
                          const std::string& key, const char* what) {
  const fs::path given = resolve_given(dir, value, at, key, what);
  std::error_code root_error, real_error;
  const fs::path root = fs::canonical(dir, root_error);
  const fs::path real = fs::canonical(given, real_error);
  if (root_error || real_error || !is_inside(root, real))
    at.fail(key, "'" + value + "' is outside the description's folder " +
                     Sandbox::display_name(dir) + " (a " + what +
                     " must be a file inside it, as include() is)");
  return given;
}

// The default file of the shipped data: beside the description, else in data_hw_dir().
fs::path resolve_default(const fs::path& dir, const fs::path& relative) {
  std::error_code ec;
  if (fs::is_regular_file(dir / relative, ec)) return (dir / relative).lexically_normal();
  const fs::path shipped = data_hw_dir() / relative;
  if (fs::is_regular_file(shipped, ec)) return shipped.lexically_normal();
  return {};
}

// "drive_nodes[1]" -> "drive_nodes.left_knee", "foot_nodes[0]" -> "foot_nodes.left".
std::string dotted(const std::string& field) {
  static const std::regex index(R"((\w+)\[(\d)\])");
  std::string out;
  auto begin = std::sregex_iterator(field.begin(), field.end(), index);
  std::size_t last = 0;
  for (auto it = begin; it != std::sregex_iterator(); ++it) {
    const auto& m = *it;
    out += field.substr(last, static_cast<std::size_t>(m.position()) - last);
    const int i = std::stoi(m[2]);
    const std::string name = m[1];
    const bool feet = name == "foot_nodes";
    out += name + "." + ((feet ? i < 2 : i < 4) ? (feet ? kFootKeys[i] : kJointKeys[i]) : "?");
    last = static_cast<std::size_t>(m.position() + m.length());
  }
  return out + field.substr(last);
}

void check_node_ids(const engine::ExoConfig& e, const std::string& exo, const Locator& at) {
  std::vector<std::pair<std::string, unsigned>> ids{{exo + ".master_node", e.hw.master_node}};
  for (int j = 0; j < 4; ++j)
    ids.emplace_back(exo + ".drive_nodes." + kJointKeys[j], e.hw.drive_nodes[j]);
  for (int j = 0; j < 4; ++j)
    ids.emplace_back(exo + ".strain_nodes." + kJointKeys[j], e.hw.strain_nodes[j]);
  for (int f = 0; f < 2; ++f)
    ids.emplace_back(exo + ".foot_nodes." + kFootKeys[f], e.hw.foot_nodes[f]);
  if (e.hw.handle.present) ids.emplace_back(exo + ".handle.node", e.hw.handle.node);
  for (std::size_t i = 0; i < ids.size(); ++i)
    for (std::size_t k = 0; k < i; ++k)
      if (ids[i].second == ids[k].second) {
        ScriptError err(at.where_any({ids[i].first, ids[k].first}),
                        ids[i].first + ": node id " + std::to_string(ids[i].second) +
                            " is used twice (also " + ids[k].first +
                            "): every node on an exo's bus needs its own id");
        err.key = ids[i].first;
        throw err;
      }
}

// A Linux network interface name as the kernel takes it (IFNAMSIZ is 16 with the NUL), and only
// characters that need no quoting anywhere the name is passed on (ip link, a shell, a log).
void check_interface_name(const std::string& name, const std::string& key, const Locator& at) {
  constexpr std::size_t kMaxInterfaceName = 15;
  const bool allowed = std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
  });
  if (!allowed || name.size() > kMaxInterfaceName || name == "." || name == "..")
    at.fail(key, "\"" + name + "\" is not a network interface name: 1 to " +
                     std::to_string(kMaxInterfaceName) +
                     " letters, digits, '_', '-' or '.' (can0, vcan1)");
}

std::string number_text(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

// The drive's torque unit is 1/1000 of the rated motor torque times the gear ratio: a mapping
// with a wrong gear ratio either cannot command the torque the limits allow (the int16 target
// torque, 0x6071) or cannot hold the drive's torque limit (the uint16 of 0x6072). Say so at the
// mapping, naming its values, rather than at whichever register overflows first.
void check_torque_units(lua_State* L, int table, const engine::ExoConfig& e,
                        const SafetyLimits& limits, const std::string& exo, const Locator& at) {
  for (int j = 0; j < 4; ++j) {
    const devices::DriveMapping& d = e.hw.drives[j];
    const double unit = d.torque_unit();
    if (!(unit > 0) || !std::isfinite(unit)) continue;  // validate() names the field
    const std::string drive = exo + ".drives." + kJointKeys[j];
    const std::string mapping =
        "1 drive torque unit = motor_rated_torque " + number_text(d.motor_rated_torque) +
        " Nm x gear_ratio " + number_text(d.gear_ratio) + " / 1000 = " + number_text(unit) + " Nm";
    const bool gear_written =
        raw_present(L, table, {exo.c_str(), "drives", kJointKeys[j], "gear_ratio"});
    const bool rated_written =
        raw_present(L, table, {exo.c_str(), "drives", kJointKeys[j], "motor_rated_torque"});
    const std::string mapping_key =
        drive + (rated_written && !gear_written ? ".motor_rated_torque" : ".gear_ratio");
    const double reach = std::numeric_limits<std::int16_t>::max() * unit;
    const double wanted = limits.motor_torque[j];
    if (reach < wanted)
      at.fail(mapping_key,
              "the drive can command at most 32767 torque units (0x6071) = " + number_text(reach) +
                  " Nm at the joint, below limits.motor_torque." + (j % 2 == 0 ? "hip " : "knee ") +
                  number_text(wanted) + " Nm (" + mapping + "; the X2's gear_ratio is " +
                  number_text(devices::DriveMapping{}.gear_ratio) + ")");
    const double units = e.hw.drive_torque_limit / unit;
    if (units > std::numeric_limits<std::uint16_t>::max()) {
      // The default limit fitting this mapping, the limit written is what is wrong.
      const bool limit_at_fault = devices::X2Config{}.drive_torque_limit / unit <=
                                  std::numeric_limits<std::uint16_t>::max();
      at.fail(limit_at_fault ? exo + ".drive_torque_limit" : mapping_key,
              "drive_torque_limit " + number_text(e.hw.drive_torque_limit) + " Nm is " +
                  number_text(units) + " torque units at " + kJointKeys[j] +
                  ", more than the drive's 65535 (0x6072) (" + mapping + ")");
    }
  }
}

// The models the engine and the simulated plants build from the URDF, built once here (0.4 ms
// each): what they refuse is refused with the description, before a session folder exists.
void check_models(const HardwareDescription& hw, const Locator& at) {
  const auto build = [&](const std::string& key, const fs::path& urdf,
                         const model::ModelParameters& params) {
    try {
      (void)model::ExoModel::load(urdf, params);
    } catch (const std::exception& e) {
      at.fail(key, e.what());
    }
  };
  for (int i = 0; i < engine::kExos; ++i) {
    const std::string exo = i == 0 ? "A" : "B";
    build("urdf", hw.dyad.urdf, hw.dyad.exo[i].model);
    if (!hw.simulated) continue;
    const sim::SimulatedExoConfig& plant = hw.simulator.plant[i];
    const bool own_urdf = !plant.urdf.empty();
    build("simulator." + exo + (own_urdf ? ".urdf" : ""), own_urdf ? plant.urdf : hw.dyad.urdf,
          plant.exo);
  }
}

// The reference trajectory the feedback page and the simulated users follow, read as the
// display reads it.
void check_reference(const fs::path& file, const Locator& at) {
  if (file.empty()) return;
  const std::string shown = Sandbox::display_name(file);
  try {
    (void)display::ReferenceTrajectory::parse(read_input_file(file, shown, "reference trajectory"),
                                              shown);
  } catch (const std::exception& e) {
    at.fail("feedback_reference", e.what());
  }
}

// DyadConfig::validate()'s message ("dyad: exo A: X2 'A': heartbeat.drive_consumer_ms: ...")
// with the line of the key it names, when it names one.
[[noreturn]] void rethrow_validation(const std::string& message, const engine::DyadConfig& d,
                                     const Locator& at) {
  std::string rest = message.rfind("dyad: ", 0) == 0 ? message.substr(6) : message;
  std::string prefix;
  for (int i = 0; i < engine::kExos; ++i) {
    const std::string exo = "exo " + d.exo[i].hw.name + ": ";
    if (rest.rfind(exo, 0) == 0) {
      prefix = i == 0 ? "A." : "B.";
      rest = rest.substr(exo.size());
      const std::string x2 = "X2 '" + d.exo[i].hw.name + "': ";
      if (rest.rfind(x2, 0) == 0) rest = rest.substr(x2.size());
    }
  }
  std::string field = rest.substr(0, rest.find(": "));
  if (field.find(' ') != std::string::npos) field.clear();
  throw ScriptError(field.empty() ? at.file() : at.where_nearest(prefix + dotted(field)), message);
}

// The keys an override may name: every real-exo bound, per exo under A and B.
std::vector<std::string> overridable_keys() {
  std::vector<std::string> keys;
  for (const engine::RealExoBound& b : engine::real_exo_bounds())
    for (const char* exo : b.per_exo ? std::vector<const char*>{"A.", "B."} : std::vector{""})
      keys.push_back(exo + std::string(b.key));
  return keys;
}

}  // namespace

// The values' own checks (blank, too long, needed) are DyadConfig::validate()'s.
void hwkeys::read_overrides(const ReadContext& c, int idx, const std::string& path,
                            std::vector<engine::SafetyOverride>& out) {
  lua_State* L = c.L;
  idx = lua_absindex(L, idx);
  detail::expect_table(c, idx, path);
  static const std::vector<std::string> known = overridable_keys();
  std::vector<engine::SafetyOverride> read;
  lua_pushnil(L);
  while (lua_next(L, idx) != 0) {
    if (lua_type(L, -2) != LUA_TSTRING)
      c.fail(path,
             "keys are the key paths overridden, as strings ([\"A.handle.present\"] = "
             "\"why\"), got " +
                 describe_value(L, -2));
    const std::string key = lua_tostring(L, -2);
    const std::string at = path + "." + key;
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      std::string why = "'" + key + "' is not a bound of real exos that can be overridden";
      if (auto hint = closest(key, known)) why += " (did you mean '" + *hint + "'?)";
      c.fail(at, why + "; exodyad-safety(7) lists them");
    }
    read.push_back({key, detail::read_string(c, lua_gettop(L), at)});
    lua_pop(L, 1);
  }
  // Lua's hash order is not the file's: the log lists them sorted.
  std::sort(read.begin(), read.end(), [](const auto& a, const auto& b) { return a.key < b.key; });
  out = std::move(read);
}

std::vector<FieldDoc> hardware_fields() { return hwkeys::registry().schema.fields(); }

SafetyLimits safety_limits_of(const engine::DyadConfig& dyad) {
  SafetyLimits l;
  const control::JointLimits& j = dyad.exo[0].wecc.limits;
  l.motor_torque = j.torque_max;
  l.velocity = j.velocity_max;
  l.power = j.power_max;
  l.position_min = j.q_min;
  l.position_max = j.q_max;
  l.coupling = dyad.coupling_limits;
  return l;
}

void apply_limits(const SafetyLimits& l, engine::DyadConfig& dyad) {
  for (engine::ExoConfig& e : dyad.exo) {
    control::JointLimits& j = e.wecc.limits;
    j.torque_max = l.motor_torque;
    j.velocity_max = l.velocity;
    j.power_max = l.power;
    j.q_min = l.position_min;
    j.q_max = l.position_max;
  }
  dyad.coupling_limits = l.coupling;
}

HardwareDescription describe_dyad(const engine::DyadConfig& dyad, std::string name) {
  HardwareDescription h;
  h.name = std::move(name);
  h.dyad = dyad;
  h.limits = safety_limits_of(dyad);
  h.feedback_reference = resolve_default(data_hw_dir(), "reference/normative-ankle.csv");
  return h;
}

void validate_dyad(const HardwareDescription& hw) {
  hw.dyad.validate();
  if (hw.simulated) {
    backends::validate_simulated(hw.dyad, hw.simulator);
  } else {
    backends::validate_real_exos(hw.dyad);
  }
}

std::unique_ptr<engine::BusBackend> make_backend(const HardwareDescription& hw,
                                                 backends::SimulatedBackend** simulated) {
  if (simulated != nullptr) *simulated = nullptr;
  if (!hw.simulated) return backends::make_socketcan_backend(hw.dyad);
  auto b = backends::make_simulated_backend(described_dyad(hw), hw.simulator);
  if (simulated != nullptr) *simulated = b.get();
  return b;
}

HardwareDescription simulated_variant(const HardwareDescription& hw) {
  HardwareDescription s = hw;
  s.simulated = true;
  // The simulated devices are not the ones a calibration was made with: their serials are not
  // expected, its values are kept.
  const auto on_simulator = [](engine::DyadConfig& d) {
    for (engine::ExoConfig& e : d.exo) {
      e.hw.can_interface = std::string(backends::kSimulatedInterface);
      e.hw.imu_interface = std::string(backends::kSimulatedInterface);
      e.hw.calibrated_serials.clear();
    }
  };
  on_simulator(s.dyad);
  if (s.as_described) on_simulator(*s.as_described);
  return s;
}

std::vector<HardwareValue> hardware_values(const HardwareDescription& hw) {
  std::vector<HardwareValue> out;
  for (const hwkeys::Probe& p : hwkeys::registry().probes) out.push_back({p.path, p.value(hw)});
  return out;
}

fs::path data_hw_dir() {
  std::error_code ec;
  const fs::path source = fs::path(kSourceDir) / "hw";
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    // An installed binary, whatever the prefix: PREFIX/bin/exodyad, PREFIX/share/exodyad/hw.
    const fs::path beside = exe.parent_path().parent_path() / "share/exodyad/hw";
    if (fs::is_regular_file(beside / "sim-dyad.lua", ec)) return beside;
    // A binary of this build tree describes the tree it was built from, not whatever version
    // was installed last.
    const fs::path rel = exe.lexically_relative(fs::path(kBinaryDir).lexically_normal());
    if (!rel.empty() && *rel.begin() != ".." && fs::is_regular_file(source / "sim-dyad.lua", ec))
      return source;
  }
  const fs::path installed = fs::path(kInstalledDataDir) / "hw";
  if (fs::is_regular_file(installed / "sim-dyad.lua", ec)) return installed;
  return source;
}

void validate_for_real_time(const HardwareDescription& hw) {
  try {
    hw.dyad.validate_for_real_time();
  } catch (const std::invalid_argument& e) {
    rethrow_validation(e.what(), hw.dyad, Locator(hw.file.empty() ? hw.name : hw.file, hw.text));
  }
}

void check_startable(const HardwareDescription& hw) {
  const engine::DyadConfig& d = hw.dyad;
  for (const engine::ExoConfig& e : d.exo) {
    const devices::BusLoad load = devices::bus_load(e.hw, d.rate_hz, e.bitrate);
    const bool imu_channel = e.hw.imu.present && e.hw.imu.separate_channel;
    const double worst = std::max(load.main_percent, imu_channel ? load.imu_percent : 0.0);
    if (worst <= d.bus_load_ceiling) continue;
    char b[200];
    std::snprintf(b, sizeof b,
                  "exo %s's %s channel would carry %.1f %% at %g Hz (worst-case bit stuffing, "
                  "heartbeats included), above the ceiling of %g %%",
                  e.hw.name.c_str(), load.main_percent >= worst ? "main" : "IMU", worst, d.rate_hz,
                  d.bus_load_ceiling);
    throw ScriptError(hw.file.empty() ? hw.name : hw.file,
                      std::string("bus_load_ceiling: ") + b +
                          "; lower rate_hz, map the PDOs more compactly or move nodes to another "
                          "channel");
  }
}

HardwareDescription load_hardware(const fs::path& file, const SandboxOptions& options) {
  const std::string shown = Sandbox::display_name(file);
  const std::string text = read_input_file(file, shown, "hardware description");
  const Locator at(shown, text);
  const fs::path dir = fs::absolute(file).parent_path();
  const ReturnedTable table(file, options, "hardware description");
  const ReadContext ctx = table.context();
  lua_State* L = ctx.L;

  const bool simulated = peek_simulated(L, table.index());
  engine::DyadConfig base = simulated ? backends::simulated_dyad_defaults() : engine::DyadConfig{};
  if (!simulated)
    for (engine::ExoConfig& e : base.exo) e.hw.can_interface.clear(), e.hw.imu_interface.clear();
  HardwareDescription hw = describe_dyad(base, file.stem().string());
  hw.simulated = simulated;
  hw.file = shown;
  hw.text = text;
  hw.dyad.urdf.clear();
  hw.feedback_reference.clear();
  try {
    hwkeys::registry().schema.read(ctx, table.index(), hw);
  } catch (const ScriptError& e) {
    ScriptError located(at.where_nearest(e.key), e.reason());  // a missing key: its table
    located.key = e.key;
    throw located;
  }

  // Files the description names, relative to its folder.
  if (hw.dyad.urdf.empty()) {
    hw.dyad.urdf = resolve_default(dir, "x2.urdf");
    if (hw.dyad.urdf.empty())
      at.fail("urdf", "no x2.urdf beside the description nor in " +
                          Sandbox::display_name(data_hw_dir()) + ": name the X2's URDF");
  } else {
    hw.dyad.urdf = resolve_given(dir, hw.dyad.urdf.string(), at, "urdf", "URDF");
  }
  if (hw.feedback_reference.empty()) {
    hw.feedback_reference = resolve_default(dir, "reference/normative-ankle.csv");
  } else {
    hw.feedback_reference = resolve_given(dir, hw.feedback_reference.string(), at,
                                          "feedback_reference", "reference trajectory");
  }
  for (int i = 0; i < engine::kExos; ++i) {
    const char* exo = i == 0 ? "A" : "B";
    const std::string key = std::string("simulator.") + exo;
    sim::SimulatedExoConfig& plant = hw.simulator.plant[i];
    if (!plant.urdf.empty())
      plant.urdf = resolve_given(dir, plant.urdf.string(), at, key + ".urdf", "URDF");
    if (const auto user = raw_string(L, table.index(), {"simulator", exo, "user"})) {
      const fs::path p = resolve_confined(dir, *user, at, key + ".user", "user profile");
      hw.simulator.users[i] = load_user_profile(p, options);
      hw.user_files[i] = Sandbox::display_name(p);
    }
  }

  if (auto reason = validate(hw.limits))
    throw ScriptError(at.where_nearest(reason->substr(0, reason->find(':'))), *reason);
  apply_limits(hw.limits, hw.dyad);

  for (int i = 0; i < engine::kExos; ++i) {
    const std::string exo = i == 0 ? "A" : "B";
    const engine::ExoConfig& e = hw.dyad.exo[i];
    if (!hw.simulated) {
      if (e.hw.can_interface.empty())
        at.fail(exo + ".can_interface",
                "missing: a dyad of real exos needs each exo's CAN interface (or simulated = true "
                "for the built-in simulator)");
      if (e.hw.imu.present && e.hw.imu.separate_channel && e.hw.imu_interface.empty())
        at.fail(exo + ".imu_interface",
                "missing: the IMU has its own channel (imu.separate_channel), so name its "
                "interface, or set imu.separate_channel = false");
      // An interface the dyad does not use still must not be empty for validate().
      if (e.hw.imu_interface.empty()) hw.dyad.exo[i].hw.imu_interface = e.hw.can_interface;
      check_interface_name(e.hw.can_interface, exo + ".can_interface", at);
      check_interface_name(e.hw.imu_interface, exo + ".imu_interface", at);
    }
    check_node_ids(e, exo, at);
    check_torque_units(L, table.index(), e, hw.limits, exo, at);
  }
  try {
    validate_dyad(hw);
  } catch (const std::invalid_argument& e) {
    rethrow_validation(e.what(), hw.dyad, at);
  }
  check_models(hw, at);
  check_reference(hw.feedback_reference, at);
  if (std::optional<Calibration> c = load_calibration(calibration_path(file), hw, options)) {
    hw.as_described = hw.dyad;
    apply_calibration(*c, hw.dyad);
    hw.calibration = std::make_shared<const Calibration>(std::move(*c));
  }
  return hw;
}

}  // namespace exodyad::script
