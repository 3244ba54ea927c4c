#pragma once
// What a session folder says about itself in session.json: the session (protocol, hardware,
// software, users, start time, rate) and each trial's condition (TrialInfo), so that the report
// can be made from the files alone. These types allocate freely: they are filled outside the
// real-time loop (the script thread, the engine's setup) and written by the writer thread.
//
// The coupling description mirrors coupling::CouplingSettings (the log layer does not depend on
// the coupling layer; the engine copies the fields): space none/joint/task, direction
// bidirectional / B follows A / A follows B / asymmetric, gains in SI.
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "log/loop_timing.hpp"

namespace exodyad::log {

// A session file that cannot be read: the message names the file and where ("file:line: why").
class FormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class CouplingSpace : std::uint8_t { None, Joint, Task };
enum class CouplingDirection : std::uint8_t { Bidirectional, BFollowsA, AFollowsB, Asymmetric };
const char* to_string(CouplingSpace space);          // "none", "joint", "task"
const char* to_string(CouplingDirection direction);  // "bidirectional", "b_follows_a", ...

// One channel's gains, SI. Joint arrays in the actuated order [hip_L, knee_L, hip_R, knee_R];
// task arrays (x, y).
struct CouplingGains {
  std::array<double, 4> k{};        // Nm/rad
  std::array<double, 4> c{};        // Nm s/rad
  std::array<double, 4> q0{};       // rad, neutral of q_A - q_B
  std::array<double, 2> task_k{};   // N/m
  std::array<double, 2> task_c{};   // N s/m
  std::array<double, 2> task_r0{};  // m, neutral of r_A - r_B
};

struct CouplingDescription {
  CouplingSpace space = CouplingSpace::None;
  CouplingDirection direction = CouplingDirection::Bidirectional;
  CouplingGains gains;    // the coupling's gains; in Asymmetric, the channel acting on A
  CouplingGains gains_b;  // Asymmetric only: the channel acting on B
  // True if the trial renders any coupling (a space other than none with a non-zero gain).
  bool coupled() const;
};

// Visual feedback of a desired ankle trajectory (the paper's unidirectional condition).
struct FeedbackSettings {
  bool enabled = false;
  int user = 0;          // 0 = A, 1 = B
  bool left_leg = true;  // the leg whose ankle is shown
  double scale_x = 1.0;  // scale of the reference trajectory, horizontal
  double scale_y = 1.0;  // vertical
};

struct TrialInfo {
  int index = 0;                // 1-based, unique in the session; rows carry it
  std::string name;             // "soft", "hard_q0_hip" (file names use a sanitized copy)
  double planned_duration = 0;  // s, 0 = open-ended
  CouplingDescription coupling;
  FeedbackSettings feedback;
  std::string description;  // free text from the protocol
};

// A trial as the session folder records it.
struct TrialRecord {
  TrialInfo info;
  std::string file;        // CSV file name inside the session folder
  std::uint64_t rows = 0;  // rows written so far (final once ended)
  bool ended = false;      // its trial_end event was processed and the file closed
  double first_time = 0;   // s, time of its first row (0 if none)
  double last_time = 0;    // s, time of its last row
};

struct UserInfo {
  std::string id;       // pseudonymous id, e.g. "A" or "S017"
  std::string profile;  // profile name or description (simulated user profile, body data)
};

struct SessionInfo {
  std::string protocol_name;         // used in the default folder name
  std::string protocol_path;         // where the protocol file was read from
  std::string protocol_source;       // its full text (copied into session.json)
  std::string hardware_name;         // hardware description name or path
  std::string hardware_description;  // its full text
  std::string software_version;
  std::array<UserInfo, 2> users;   // [A, B]
  std::int64_t start_unix_ns = 0;  // wall-clock start, ns since the epoch (UTC)
  double rate_hz = 0;              // tick rate
};

// A file the protocol include()d, as the run loaded it.
struct IncludedFile {
  std::string path;    // as the run displayed it (relative to its working directory when inside)
  std::string source;  // the full text that was loaded
  std::string sha256;  // hex SHA-256 of source
};

struct SessionEnd {
  bool closed = false;  // the writer closed the session (false after a crash)
  std::uint64_t rows_written = 0;
  std::uint64_t rows_dropped = 0;  // ring full
  std::uint64_t events_dropped = 0;
  std::string failure;  // the writer's failure message, empty if none
};

struct SessionFile {
  int format_version = 1;
  SessionInfo info;
  std::string protocol_sha256;         // hex SHA-256 of protocol_source
  std::vector<IncludedFile> includes;  // in the order the run first loaded them
  std::vector<TrialRecord> trials;
  SessionEnd end;
  // The loop's timing, recorded when the engine's loop has stopped (absent before, and in
  // folders written before it was recorded).
  std::optional<LoopTiming> loop_timing;
};

// File name of a trial's CSV: "trial_01_soft.csv" (name reduced to [A-Za-z0-9_-], max 40).
std::string trial_file_name(int index, std::string_view name);

// `text` with each byte that is not part of well-formed UTF-8 replaced by U+FFFD: what a JSON
// string can hold.
std::string json_safe_text(std::string_view text);

// session.json text and back. parse throws FormatError naming `source` (the file's path) and
// the line/field at fault.
std::string to_json(const SessionFile& session);
SessionFile parse_session_json(std::string_view text, const std::string& source);
SessionFile read_session_json(const std::filesystem::path& file);

}  // namespace exodyad::log
