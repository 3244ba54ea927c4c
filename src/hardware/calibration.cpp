// The calibration file: read with a Schema (so its errors name file, line and key as a
// description's do), written as plain Lua, applied to the dyad's configuration.
#include "hardware/calibration.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <system_error>

#include "hardware/hardware.hpp"
#include "script/returned_table.hpp"
#include "script/schema.hpp"

namespace exodyad::script {

namespace fs = std::filesystem;

namespace {

constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr const char* kJointKeys[devices::kJoints] = {"left_hip", "left_knee", "right_hip",
                                                      "right_knee"};
constexpr const char* kFootKeys[devices::kFeet] = {"left", "right"};

// The file as written: serial numbers by role, NaN where absent.
struct SerialText {
  std::array<double, devices::kJoints> drives{kNone, kNone, kNone, kNone};
  std::array<double, devices::kJoints> strain{kNone, kNone, kNone, kNone};
  std::array<double, devices::kFeet> feet{kNone, kNone};
  double handle = kNone;
};
struct StepText {
  bool present = false;
  std::time_t made = 0;
  std::array<double, devices::kJoints> values{};
  double value = 0;
};
struct ExoText {
  SerialText serials;
  StepText strain, imu, home;
};
struct FileText {
  std::string description;
  std::array<ExoText, engine::kExos> exo;
};

template <class T, std::size_t N>
Schema<T> numbers(const std::string& what, const char* const (&keys)[N], NumberSpec spec,
                  std::function<std::array<double, N>&(T&)> access) {
  Schema<T> s(what);
  for (std::size_t i = 0; i < N; ++i)
    s.number(keys[i], spec, "", [access, i](T& t, double v) { access(t)[i] = v; });
  return s;
}

NumberSpec serial_spec() {
  NumberSpec n;
  n.min = 0;
  n.max = 4294967295.0;
  n.integer = true;
  return n;
}

Schema<SerialText> serial_schema() {
  using S = SerialText;
  Schema<S> s("serials");
  s.table<S>("drives",
             numbers<S, 4>(
                 "drives", kJointKeys, serial_spec(), [](S & x) -> auto& { return x.drives; }),
             "the drives' serials", [](S& x) -> S& { return x; });
  s.table<S>("strain",
             numbers<S, 4>(
                 "strain", kJointKeys, serial_spec(), [](S & x) -> auto& { return x.strain; }),
             "the strain gauges' serials", [](S& x) -> S& { return x; });
  s.table<S>("feet",
             numbers<S, 2>(
                 "feet", kFootKeys, serial_spec(), [](S & x) -> auto& { return x.feet; }),
             "the foot sensors' serials", [](S& x) -> S& { return x; });
  s.number("handle", serial_spec(), "the handle's serial", [](S& x, double v) { x.handle = v; });
  return s;
}

void read_date(StepText& t, const ReadContext& c, int idx, const std::string& path) {
  const std::string text = detail::read_string(c, idx, path);
  const std::optional<std::time_t> when = parse_utc(text);
  if (!when) c.fail(path, "expected a UTC time as \"2026-12-22T14:03:11Z\", got \"" + text + "\"");
  t.made = *when;
}

Schema<StepText> step_schema(CalibrationStep step) {
  using T = StepText;
  Schema<T> s(std::string(to_string(step)));
  s.custom("date", "string", "required", "when the step was made (UTC)", read_date, true);
  NumberSpec n;
  n.required = true;
  switch (step) {
    case CalibrationStep::Strain:
      n.unit = "raw";
      s.table<T>(
          "offset_raw",
          numbers<T, 4>(
              "offset_raw", kJointKeys, n, [](T & x) -> auto& { return x.values; }),
          "each gauge's raw reading at zero torque", [](T& x) -> T& { return x; }, true);
      break;
    case CalibrationStep::Imu:
      n.unit = "deg";
      n.min = -90;
      n.max = 90;
      s.number("pitch_offset", n, "the IMU's pitch with the backpack upright",
               [](T& x, double v) { x.value = v * kDeg; });
      break;
    case CalibrationStep::Home:
      n.unit = "counts";
      n.integer = true;
      n.min = -2147483648.0;
      n.max = 2147483647.0;
      s.table<T>(
          "offset_counts",
          numbers<T, 4>(
              "offset_counts", kJointKeys, n, [](T & x) -> auto& { return x.values; }),
          "each drive's counts at anatomical zero", [](T& x) -> T& { return x; }, true);
      break;
  }
  return s;
}

Schema<FileText> file_schema() {
  Schema<FileText> s("calibration");
  s.string("description", false, "none", "the description it was made for",
           [](FileText& f, const std::string& v) { f.description = v; });
  for (int i = 0; i < engine::kExos; ++i) {
    Schema<ExoText> e(i == 0 ? "A" : "B");
    e.table<SerialText>(
        "serials", serial_schema(), "the nodes' serials (0x1018:04)",
        [](ExoText& x) -> SerialText& { return x.serials; }, true);
    e.table<StepText>("strain", step_schema(CalibrationStep::Strain), "the strain step",
                      [](ExoText& x) -> StepText& {
                        x.strain.present = true;
                        return x.strain;
                      });
    e.table<StepText>("imu", step_schema(CalibrationStep::Imu), "the imu step",
                      [](ExoText& x) -> StepText& {
                        x.imu.present = true;
                        return x.imu;
                      });
    e.table<StepText>("home", step_schema(CalibrationStep::Home), "the home step",
                      [](ExoText& x) -> StepText& {
                        x.home.present = true;
                        return x.home;
                      });
    s.table<ExoText>(i == 0 ? "A" : "B", std::move(e), "exo " + std::string(i ? "B" : "A"),
                     [i](FileText& f) -> ExoText& { return f.exo[i]; });
  }
  return s;
}

// The serial a node has in the text (by its role and joint), NaN when none.
double serial_of(const SerialText& s, const devices::X2Config& hw, devices::NodeId node) {
  const devices::NodeInfo info = devices::node_info(hw, node);
  switch (info.role) {
    case devices::NodeRole::Drive:
      return s.drives[info.index];
    case devices::NodeRole::StrainGauge:
      return s.strain[info.index];
    case devices::NodeRole::Foot:
      return s.feet[info.index];
    case devices::NodeRole::Handle:
      return s.handle;
    default:
      return kNone;
  }
}

// The nodes of an exo in X2Device's configuration order.
std::vector<devices::NodeId> nodes_of(const devices::X2Config& hw) {
  std::vector<devices::NodeId> n(hw.drive_nodes.begin(), hw.drive_nodes.end());
  n.insert(n.end(), hw.strain_nodes.begin(), hw.strain_nodes.end());
  n.insert(n.end(), hw.foot_nodes.begin(), hw.foot_nodes.end());
  if (hw.handle.present) n.push_back(hw.handle.node);
  return n;
}

std::string number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

template <class A>
std::string joint_table(const A& values) {
  std::string s = "{";
  for (int j = 0; j < devices::kJoints; ++j)
    s += std::string(j ? ", " : " ") + kJointKeys[j] + " = " + number(values[j]);
  return s + " }";
}

}  // namespace

const char* to_string(CalibrationStep step) {
  switch (step) {
    case CalibrationStep::Strain:
      return "strain";
    case CalibrationStep::Imu:
      return "imu";
    case CalibrationStep::Home:
      break;
  }
  return "home";
}

bool ExoCalibration::has(CalibrationStep step) const {
  switch (step) {
    case CalibrationStep::Strain:
      return strain_offset_raw.has_value();
    case CalibrationStep::Imu:
      return pitch_offset.has_value();
    case CalibrationStep::Home:
      break;
  }
  return offset_counts.has_value();
}

fs::path calibration_path(const fs::path& description) {
  fs::path p = description;
  return p.replace_filename(description.stem().string() + ".calibration.lua");
}

std::string utc_text(std::time_t t) {
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return b;
}

std::optional<std::time_t> parse_utc(const std::string& text) {
  std::tm tm{};
  const char* end = strptime(text.c_str(), "%Y-%m-%dT%H:%M:%SZ", &tm);
  if (end == nullptr || *end != '\0') return std::nullopt;
  return timegm(&tm);
}

std::optional<Calibration> load_calibration(const fs::path& file, const HardwareDescription& hw,
                                            const SandboxOptions& options) {
  std::error_code ec;
  if (!fs::exists(file, ec)) return std::nullopt;
  static const Schema<FileText> schema = file_schema();
  FileText text;
  load_returned_table(file, schema, text, options, "", "calibration file");
  Calibration c;
  c.file = Sandbox::display_name(file);
  c.description = text.description;
  for (int i = 0; i < engine::kExos; ++i) {
    const ExoText& t = text.exo[i];
    ExoCalibration& e = c.exo[i];
    const devices::X2Config& x = described_dyad(hw).exo[i].hw;
    for (devices::NodeId n : nodes_of(x)) {
      const double s = serial_of(t.serials, x, n);
      e.serials.push_back(
          {n, std::isnan(s) ? std::nullopt : std::optional(static_cast<std::uint32_t>(s))});
    }
    if (t.strain.present) {
      e.strain_offset_raw = t.strain.values;
      e.made[0] = t.strain.made;
    }
    if (t.imu.present) {
      e.pitch_offset = t.imu.value;
      e.made[1] = t.imu.made;
    }
    if (t.home.present) {
      std::array<std::int32_t, devices::kJoints> counts{};
      for (int j = 0; j < devices::kJoints; ++j)
        counts[j] = static_cast<std::int32_t>(t.home.values[j]);
      e.offset_counts = counts;
      e.made[2] = t.home.made;
    }
  }
  return c;
}

std::string calibration_text(const Calibration& c, const engine::DyadConfig& dyad) {
  std::string s =
      "-- Written by exodyad calibrate (exodyad-hw(5), CALIBRATION FILE): the devices' serial\n"
      "-- numbers (0x1018:04) and the results of each step, dated (UTC). Redo a step with\n"
      "-- exodyad calibrate rather than editing it.\n"
      "return {\n";
  if (!c.description.empty()) s += "  description = \"" + c.description + "\",\n";
  for (int i = 0; i < engine::kExos; ++i) {
    const ExoCalibration& e = c.exo[i];
    const devices::X2Config& x = dyad.exo[i].hw;
    s += std::string("  ") + (i ? "B" : "A") + " = {\n    serials = {";
    std::string drives, strain, feet, handle;
    for (const devices::NodeSerial& n : e.serials) {
      if (!n.serial) continue;
      const devices::NodeInfo info = devices::node_info(x, n.node);
      const std::string v = std::to_string(*n.serial);
      if (info.role == devices::NodeRole::Drive)
        drives += std::string(drives.empty() ? "" : ", ") + kJointKeys[info.index] + " = " + v;
      if (info.role == devices::NodeRole::StrainGauge)
        strain += std::string(strain.empty() ? "" : ", ") + kJointKeys[info.index] + " = " + v;
      if (info.role == devices::NodeRole::Foot)
        feet += std::string(feet.empty() ? "" : ", ") + kFootKeys[info.index] + " = " + v;
      if (info.role == devices::NodeRole::Handle) handle = v;
    }
    s += "\n      drives = { " + drives + " },\n      strain = { " + strain +
         " },\n      feet = { " + feet + " },\n";
    if (!handle.empty()) s += "      handle = " + handle + ",\n";
    s += "    },\n";
    if (e.strain_offset_raw)
      s += "    strain = { date = \"" + utc_text(e.made[0]) +
           "\", offset_raw = " + joint_table(*e.strain_offset_raw) + " },\n";
    if (e.pitch_offset)
      s += "    imu = { date = \"" + utc_text(e.made[1]) +
           "\", pitch_offset = " + number(*e.pitch_offset / kDeg) + " },  -- deg\n";
    if (e.offset_counts)
      s += "    home = { date = \"" + utc_text(e.made[2]) +
           "\", offset_counts = " + joint_table(*e.offset_counts) + " },\n";
    s += "  },\n";
  }
  return s + "}\n";
}

void write_calibration(const Calibration& c, const engine::DyadConfig& dyad, const fs::path& file) {
  const fs::path tmp = fs::path(file).concat(".tmp");
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << calibration_text(c, dyad);
    if (!out.flush()) throw std::runtime_error("cannot write " + tmp.string());
  }
  std::error_code ec;
  fs::rename(tmp, file, ec);
  if (ec) throw std::runtime_error("cannot rename " + tmp.string() + ": " + ec.message());
}

void apply_calibration(const Calibration& c, engine::DyadConfig& dyad) {
  for (int i = 0; i < engine::kExos; ++i) {
    const ExoCalibration& e = c.exo[i];
    engine::ExoConfig& x = dyad.exo[i];
    x.hw.calibrated_serials = e.serials;
    x.hw.calibration_name = "the calibration " + c.file;
    if (e.strain_offset_raw) {
      for (int j = 0; j < devices::kJoints; ++j)
        x.hw.strain[j].offset_raw = (*e.strain_offset_raw)[j];
      x.hw.strain_zeroing_at_start_up = false;
    }
    if (e.pitch_offset) x.estimator.imu.pitch_offset = *e.pitch_offset;
    if (e.offset_counts)
      for (int j = 0; j < devices::kJoints; ++j)
        x.hw.drives[j].offset_counts = (*e.offset_counts)[j];
  }
}

std::string calibration_refusal(const HardwareDescription& hw, std::time_t now) {
  const std::string redo = "exodyad calibrate --hw " + hw.file;
  if (!hw.calibration)
    return "no calibration of these exos (" + calibration_path(hw.file).string() +
           " does not exist): run " + redo + " all first";
  const Calibration& c = *hw.calibration;
  for (int i = 0; i < engine::kExos; ++i) {
    const std::string exo = i ? "B" : "A";
    for (CalibrationStep step : kCalibrationSteps) {
      if (step == CalibrationStep::Imu && !hw.dyad.exo[i].hw.imu.present) continue;
      const std::string again = redo + " --exo " + exo + " " + to_string(step);
      if (!c.exo[i].has(step))
        return c.file + " holds no " + to_string(step) + " calibration of exo " + exo + ": run " +
               again;
      const std::time_t made = c.exo[i].made[static_cast<int>(step)];
      const double age = std::difftime(now, made);
      if (age > hw.calibration_max_age)
        return c.file + ": exo " + exo + "'s " + to_string(step) + " calibration of " +
               utc_text(made) + " is " + number(std::round(age / 360.0) / 10.0) +
               " h old, older than calibration_max_age (" +
               number(hw.calibration_max_age / 3600.0) + " h): redo it with " + again;
    }
  }
  return {};
}

}  // namespace exodyad::script
