#pragma once
// The calibration file `exodyad calibrate` writes beside a hardware description (hw/lab.lua:
// hw/lab.calibration.lua): a Lua chunk returning, per exo, the serial numbers (0x1018:04) of the
// nodes it was made with and the results of each step with its date:
//
//   return {
//     description = "lab.lua",
//     A = {
//       serials = { drives = { left_hip = 1, ... }, strain = { ... }, feet = { left = 33, ... },
//                   handle = 9 },
//       strain = { date = "2026-12-22T14:03:11Z", offset_raw = { left_hip = 1498.5, ... } },
//       imu = { date = "...", pitch_offset = 1.2 },            -- deg
//       home = { date = "...", offset_counts = { left_hip = -312, ... } },
//     },
//     B = { ... },
//   }
//
// load_hardware() applies it (apply_calibration): the strain offsets replace the description's
// and start-up no longer zeroes the gauges, the pitch offset replaces estimator.imu.
// pitch_offset, the encoder offsets the drives' offset_counts, and start-up refuses nodes whose
// serials differ. `exodyad run` on real exos refuses what calibration_refusal() names.
#include <array>
#include <ctime>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "devices/x2_config.hpp"
#include "engine/dyad_config.hpp"
#include "script/sandbox.hpp"

namespace exodyad::script {

struct HardwareDescription;

enum class CalibrationStep : std::uint8_t { Strain, Imu, Home };
inline constexpr std::array<CalibrationStep, 3> kCalibrationSteps{
    CalibrationStep::Strain, CalibrationStep::Imu, CalibrationStep::Home};
const char* to_string(CalibrationStep step);  // "strain", "imu", "home" (the command's words)

struct ExoCalibration {
  std::vector<devices::NodeSerial> serials;  // in the exo's configuration order
  // Each step's result and when it was made (UTC, seconds since the epoch); nullopt: not made.
  std::optional<std::array<double, devices::kJoints>> strain_offset_raw;
  std::optional<double> pitch_offset;  // rad
  std::optional<std::array<std::int32_t, devices::kJoints>> offset_counts;
  std::array<std::time_t, 3> made{};  // per CalibrationStep
  bool has(CalibrationStep step) const;
};

struct Calibration {
  std::string file;         // display path
  std::string description;  // the description's file name it was made for
  std::array<ExoCalibration, engine::kExos> exo;
};

// hw/lab.lua -> hw/lab.calibration.lua
std::filesystem::path calibration_path(const std::filesystem::path& description);

// nullopt when there is no such file. Throws ScriptError ("hw/lab.calibration.lua:7:
// A.strain.offset_raw.left_hip: ...") for a file that does not read; `hw` gives the node ids.
std::optional<Calibration> load_calibration(const std::filesystem::path& file,
                                            const HardwareDescription& hw,
                                            const SandboxOptions& options = {});

// The file's text (what write_calibration writes); `dyad` gives the node ids.
std::string calibration_text(const Calibration& c, const engine::DyadConfig& dyad);
// Writes it through a temporary file renamed over the old one; throws std::runtime_error.
void write_calibration(const Calibration& c, const engine::DyadConfig& dyad,
                       const std::filesystem::path& file);

// The calibration's values into the dyad's configuration (the steps it holds).
void apply_calibration(const Calibration& c, engine::DyadConfig& dyad);

// Why `exodyad run` refuses real exos with this description at `now`: no calibration file, a
// step missing or older than calibration_max_age, naming the step to redo; "" when none.
std::string calibration_refusal(const HardwareDescription& hw, std::time_t now);

// "2026-12-22T14:03:11Z" and back (nullopt: not that form).
std::string utc_text(std::time_t t);
std::optional<std::time_t> parse_utc(const std::string& text);

}  // namespace exodyad::script
