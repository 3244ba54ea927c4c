#pragma once
// Hardware descriptions (hw/*.lua): a Lua chunk returning a table, loaded in the protocol sandbox
// (include() confined to the file's folder, e.g. include("users/paper-a.lua")) and read with a
// Schema: unknown keys are errors with a "did you mean", types and ranges name the file, the key
// path and its line (table_lines.hpp finds the line from the whole path).
//
// The table describes the whole dyad (engine::DyadConfig): the control rate, the bus-load
// ceiling, the URDF, the safety limits (`limits`: what protocols may tighten; they are also the
// limits of WECC on both exos and of the coupling), the supervisor, the real-time settings,
// per exo (`A`, `B`: which device is user A's and which is B's) the CAN interfaces, node ids,
// drive mapping, strain-gauge and foot calibration, handle, IMU, heartbeats, model overrides,
// estimator and WECC; and for the built-in simulated dyad (`simulated = true`) the simulated
// users (hw/users/*.lua) and plants. Keys absent from the file keep the engine's defaults
// (engine::DyadConfig, or backends::simulated_dyad_defaults() and backends::SimulatorSettings
// when simulated), so hw/sim-dyad.lua loads to exactly those. hardware_fields() lists every key for
// man/ exodyad-hw.5 (the per-exo and per-plant keys once, under A and simulator.A).
#include <array>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "backends/simulated_backend.hpp"
#include "backends/simulator_settings.hpp"
#include "engine/bus_backend.hpp"
#include "engine/dyad_config.hpp"
#include "script/limits.hpp"
#include "script/sandbox.hpp"
#include "script/schema.hpp"

namespace exodyad::script {

struct HardwareDescription {
  std::string name;         // default: the file's stem
  std::string description;  // may be empty
  std::string file;         // display path, "" for a description made in C++ (describe_dyad)
  std::string text;         // the file's text (session.json), "" when made in C++
  SafetyLimits limits;      // what protocols may tighten (also in dyad: WECC's and the coupling's)
  engine::DyadConfig dyad;  // everything the engine is configured with, SI
  // Whether the buses are the built-in simulated dyad's (the key `simulated`), and its settings:
  // for the simulated backend (backends::SimulatedBackend), never for the engine.
  bool simulated = false;
  backends::SimulatorSettings simulator;
  // The recorded ankle path the visual feedback scales (display::ReferenceTrajectory file).
  std::filesystem::path feedback_reference;
  // The simulated users' files as given (display paths), "" for a built-in profile.
  std::array<std::string, engine::kExos> user_files;
  // run on real exos refuses a calibration step older than this (s; the key in hours).
  double calibration_max_age = 24 * 3600.0;
  // The calibration file beside the description (calibration.hpp), when there is one: `dyad`
  // holds its values, `as_described` the dyad before they were applied, which is what the
  // simulated devices are (their true offsets are the description's plus the simulator's).
  std::shared_ptr<const struct Calibration> calibration;
  std::optional<engine::DyadConfig> as_described;
};

// The dyad as the description writes it, without the calibration: the simulated devices'.
inline const engine::DyadConfig& described_dyad(const HardwareDescription& hw) {
  return hw.as_described ? *hw.as_described : hw.dyad;
}

// The backend the description names, built from it (the simulated dyad or SocketCAN); throws as
// its factory (std::invalid_argument). simulated: where the simulated backend is returned too
// (nullptr for real exos), for the visual reference and the tests' fault injection.
std::unique_ptr<engine::BusBackend> make_backend(const HardwareDescription& hw,
                                                 backends::SimulatedBackend** simulated = nullptr);

// What the engine (DyadConfig::validate()) and the description's backend (the simulated dyad's
// or real exos' checks) refuse; throws std::invalid_argument "dyad: ...".
void validate_dyad(const HardwareDescription& hw);

// Every key: documented paths, types, units, ranges and the engine's defaults.
std::vector<FieldDoc> hardware_fields();

// Throws ScriptError("hw/x.lua:12", "A.drives.left_knee.sign: ...") for anything wrong with the
// description, its users' files, a missing URDF or reference file, duplicate node ids and
// whatever validate_dyad() refuses (the engine's checks and the backend's).
HardwareDescription load_hardware(const std::filesystem::path& file,
                                  const SandboxOptions& options = {});

// What the real-time loop needs beyond load_hardware()'s checks (engine::DyadConfig::
// validate_for_real_time(): no exo on the Ipopt solver), for the simulated dyad run in real
// time. Throws ScriptError("hw/x.lua:40", "dyad: exo A: wecc.solver: ...").
void validate_for_real_time(const HardwareDescription& hw);

// What the engine's start-up would refuse in a description that loads: a PDO layout loading a
// channel above bus_load_ceiling at rate_hz. Throws ScriptError("hw/x.lua", "bus_load_ceiling:
// ..."). exodyad run and check call it before anything exists; load_hardware() does not, so
// that a description can be read and changed one key at a time.
void check_startable(const HardwareDescription& hw);

// A description of a dyad configured in C++ (tests, defaults): its limits taken from the dyad's
// WECC and coupling limits.
HardwareDescription describe_dyad(const engine::DyadConfig& dyad, std::string name = "built-in");

// The safety limits a dyad's configuration carries (exo A's WECC limits, hip = left hip, knee =
// left knee; the coupling limits), and back into both exos (WECC keeps its torque_rate_max).
SafetyLimits safety_limits_of(const engine::DyadConfig& dyad);
void apply_limits(const SafetyLimits& limits, engine::DyadConfig& dyad);

// The same description on the built-in simulated dyad (exodyad check's simulated run of a lab
// description): every interface "simulated", simulated = true, no calibrated serials expected,
// the rest unchanged.
HardwareDescription simulated_variant(const HardwareDescription& hw);

// Every key's value in the file's unit as text (%.17g for numbers): two descriptions whose
// values all agree configure the engine alike. Keys of absent optional tables read "absent".
struct HardwareValue {
  std::string path;
  std::string value;
};
std::vector<HardwareValue> hardware_values(const HardwareDescription& hw);

// The folder of the shipped data (sim-dyad.lua, x2.urdf, users/, reference/): PREFIX/share/
// exodyad/hw next to an installed binary; the source tree's hw/ for a binary of the build tree;
// else the configured installation's, else the source tree's.
std::filesystem::path data_hw_dir();

}  // namespace exodyad::script
