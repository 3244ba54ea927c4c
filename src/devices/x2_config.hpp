#pragma once
// The part of a hardware description about one ExoMotus X2 (docs/hardware.md): its CAN nodes, how
// the drives' counts map to anatomical joint angles, the sensors' calibration, the handle, the
// backpack IMU, heartbeat supervision and the PDO layout. Plain data with checks; the script
// layer fills it from hw/*.lua (one key per field, same names), the engine's devices
// (X2Device) and the simulator's nodes (sim::X2Nodes) both read it, so the two sides of the bus
// share one description.
//
// Joint order everywhere: [left hip, left knee, right hip, right knee].
// Units: SI inside (rad, rad/s, Nm), drive and sensor units named in each field.
#include <array>
#include <cstdint>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "canopen/cia402.hpp"
#include "canopen/types.hpp"

namespace exodyad::devices {

using canopen::NodeId;

inline constexpr int kJoints = 4;  // L hip, L knee, R hip, R knee
inline constexpr int kFeet = 2;    // left, right
inline constexpr int kButtons = 4;

// One joint's drive: encoder, velocity and torque units and the drive's sign.
//   angle [rad]  = sign * (counts - offset_counts) / counts_per_rad()
//   torque [Nm]  = sign * units * torque_unit()          (0x6071 target, 0x6077 actual)
//   velocity     = sign * units * velocity_unit / counts_per_rad()   (0x606C)
struct DriveMapping {
  // CORC X2Joint.h: 8192 counts per motor revolution x 122.5 gear ratio = 250880 counts per 90 deg.
  double encoder_counts_per_rev = 8192;  // counts per motor revolution
  double gear_ratio = 122.5;             // motor revolutions per joint revolution
  // +1: the drive's counts grow with anatomical flexion; -1 the opposite (current CORC: hips +1,
  // knees -1). Applies to position, velocity and torque alike.
  int sign = +1;
  std::int32_t offset_counts = 0;  // counts at anatomical zero (default 0)
  double velocity_unit = 0.1;      // counts/s per drive velocity unit (0x606C), default 0.1
  // Drive torque unit = 1/1000 of the rated motor torque, seen at the joint (x gear ratio):
  // 0.319 Nm x 122.5 / 1000 = 0.0390775 Nm per unit (CORC X2Joint.h).
  double motor_rated_torque = 0.319;  // Nm at the motor, default 0.319

  double counts_per_rad() const {
    return encoder_counts_per_rev * gear_ratio / (2.0 * std::numbers::pi);
  }
  double torque_unit() const { return motor_rated_torque * gear_ratio / 1000.0; }  // Nm per unit
};

// Strain gauge of one joint: torque [Nm] = (raw - offset_raw) * scale (CORC). The sign of
// `scale` makes the result anatomical: tau_strain is what the link receives from the drive.
struct StrainGaugeCalibration {
  double offset_raw = 1500;  // raw units; default 1500, re-measured at start-up (zeroing)
  double scale = 0;          // Nm per raw unit, signed
};

// The TPDO a sensor node (strain gauge, foot) sends, as the master configures it and expects
// it. CORC: TPDO 0x180 + id, two int32, the first one used. The objects the real Fourier nodes
// map are not public: 0x6402 sub 1..2 (CiA 401 "read analogue input 32-bit") is this project's
// assumption, and the simulated nodes use it.
struct SensorPdo {
  // true: written through SDO at start-up (transmission type, mapping, heartbeat); false: the
  // node's own configuration is kept and its TPDO only received (real nodes whose layout cannot
  // be written). Default true.
  bool configure = true;
  std::uint8_t transmission_type = 1;  // 1 = on every SYNC (default), 0xFF = the node's own rate
  std::uint16_t value_index = 0x6402;  // the two int32 values are sub 1 and 2; sub 1 is used
};

// Handle: node 9, TPDO 0x189 with 4 x 1 byte, a byte per button, nonzero = pressed (CORC).
struct HandleConfig {
  bool present = true;  // false: no handle node on this exo (no dead-man, no e-stop)
  NodeId node = 9;
  // Button order in the TPDO: red = 0, blue = 1, yellow = 2, green = 3 (CORC's ButtonColor).
  int dead_man_button = 3;             // green; -1 = no dead-man switch configured
  int estop_button = 0;                // red; -1 = no e-stop configured
  std::uint16_t value_index = 0x6000;  // assumption (CiA 401 "read input 8-bit"), subs 1..4
  bool configure = true;               // as SensorPdo::configure
  std::uint8_t transmission_type = 1;  // as SensorPdo::transmission_type
};

// Backpack IMU (Technaid): raw CAN, not CANopen (CORC TechnaidIMU). The request/reply exchange per
// tick is described in technaid_imu.hpp; its frame layout is an assumption to check on the device.
struct ImuConfig {
  bool present = true;
  // true: the IMU has its own CAN channel (the lab's setup), X2Device takes a second
  // Bus for it; false: it shares the drives' bus.
  bool separate_channel = true;
  std::uint16_t network_id = 1;      // the IMU's id; it replies on network_id + 16 (assumption: 1)
  std::uint16_t poll_id = 0x3F;      // where the per-tick poll goes: the broadcast id 0x3F
  bool set_mode_at_start_up = true;  // send "stop" then the quaternion + gyro mode command
  std::uint16_t reply_timeout_ms = 100;  // start-up: how long to wait for the first reply
};

// How the drives are driven and which PDOs carry their data: the drive set-up start-up writes
// to every drive of the exo (and reads back), in the spirit of a CANopen DCF.
enum class DriveMode : std::uint8_t {
  ProfileTorque,     // 0x6060 = 4: what CORC runs the X2's Copley drives in
  CyclicSyncTorque,  // 0x6060 = 10: start-up also writes 0x60C2 and 0x1006 (the SYNC period)
};
enum class PdoLayout : std::uint8_t {
  // The drive's own mapping is kept: start-up writes no PDO parameter, reads them all and
  // refuses a drive whose mapping is not the X2's factory one (x2_layout.hpp); the tick decodes
  // what it carries (5 frames per drive and cycle).
  Factory,
  // Remapped at start-up to 3 frames per drive and cycle (x2_layout.hpp), read back.
  Compact,
};
const char* to_string(DriveMode mode);    // "profile_torque", "cst" (the description's words)
const char* to_string(PdoLayout layout);  // "factory", "compact"
canopen::ModeOfOperation mode_of_operation(DriveMode mode);

struct DriveSetup {
  DriveMode drive_mode = DriveMode::CyclicSyncTorque;
  PdoLayout pdo_layout = PdoLayout::Compact;
  // 0x6007, what a drive does by itself when the engine's heartbeat stops: 1 fault (default),
  // 2 disable voltage, 3 quick stop; -1 = not written (start-up reads it and refuses 0, "no
  // action": a drive that would keep applying its last torque after the engine died).
  int abort_connection_option = 1;
  // 0x1029:1, the NMT state a communication error leads to: 0 pre-operational, 1 no change, 2
  // stopped; -1 = not written (default).
  int error_behaviour = -1;
};

// Heartbeats (CiA 301): who supervises whom, and how fast a silence becomes a fault.
struct HeartbeatTiming {
  std::uint16_t master_period_ms = 50;  // the master's own heartbeat (producer), default 50 ms
  // The drives' consumer timeout on the master (0x1016): when the engine dies, the drives reach
  // their fault reaction (zero torque) within this time by themselves. Default 150 ms; 0 = off.
  std::uint16_t drive_consumer_ms = 150;
  std::uint16_t node_period_ms = 50;       // every configured node's heartbeat (0x1017), 50 ms
  std::uint16_t master_consumer_ms = 150;  // the master's timeout per node, default 150 ms
};

// Start-up timing (blocking, wall clock, never inside a tick).
struct StartupTiming {
  std::uint16_t boot_timeout_ms = 1000;       // every node's boot-up after NMT reset communication
  std::uint16_t sdo_timeout_ms = 100;         // per SDO transfer
  std::uint16_t switch_on_timeout_ms = 500;   // all drives in Switched On after NMT start
  std::uint16_t transition_timeout_ms = 100;  // each CiA 402 transition (Cia402Timeouts)
};

// A node's serial number (0x1018:04); nullopt: the node does not answer for it.
struct NodeSerial {
  NodeId node = 0;
  std::optional<std::uint32_t> serial;
  bool operator==(const NodeSerial&) const = default;
};

struct X2Config {
  std::string name = "X2";  // for messages ("A", "B", "lab X2 #2")
  // CAN interfaces (for whoever opens the buses; X2Device takes Bus objects). The paper's lab:
  // each exo used two channels, drives/sensors and IMU.
  std::string can_interface = "can0";
  std::string imu_interface = "can1";

  // Node ids (CORC X2Robot.cpp; docs/hardware.md, Buses and nodes).
  NodeId master_node = 80;  // 80 in current CORC (100 in older versions)
  std::array<NodeId, kJoints> drive_nodes{1, 2, 3, 4};
  std::array<NodeId, kJoints> strain_nodes{17, 18, 19, 20};
  std::array<NodeId, kFeet> foot_nodes{33, 34};

  // Drives: hips +1, knees -1 (current CORC).
  std::array<DriveMapping, kJoints> drives = default_drives();
  // Drive torque limit written to 0x6072 at start-up (per mille of rated torque, rounded down),
  // Nm at the joint; the lab configures the torque trip at 100 Nm. 0 = not written.
  double drive_torque_limit = 100.0;
  // Quick stop option code (0x605A) written at start-up; -1 = the drive's default.
  int quick_stop_option = -1;
  DriveSetup drive_setup;

  // Strain gauges: scales per joint (CORC's x2 configuration), offsets re-measured at start-up.
  std::array<StrainGaugeCalibration, kJoints> strain{
      {{1500, -0.324}, {1500, -0.1326}, {1500, 0.326}, {1500, -0.137}}};
  SensorPdo strain_pdo;
  // Strain-gauge zeroing at start-up: averaged over this long, unloaded (CORC: 2 s);
  // the engine converts it to cycles at its rate.
  double strain_zeroing_time = 2.0;  // s
  // false: start-up keeps the offsets above (a calibration's, measured with the exo unloaded and
  // hanging) instead of zeroing the gauges, which with people in the exos would be loaded.
  bool strain_zeroing_at_start_up = true;
  // Whether the strain-gauge nodes calibrate themselves on an SDO upload of 0x7050:FF (CORC
  // issues it before averaging; the readings then stand still for about 1.5 s). Only `exodyad
  // calibrate strain` issues it, and only when this says the nodes support it. Default false.
  bool strain_internal_calibration = false;
  // The posture the operator holds the exo in for `exodyad calibrate home`, rad per joint
  // (default 0: standing straight, hips and knees extended).
  std::array<double, kJoints> home_posture{};
  // The serial numbers the calibration in use was made with, and its name for messages;
  // start-up refuses a node whose serial differs (other devices). Empty: nothing expected.
  std::vector<NodeSerial> calibrated_serials;
  std::string calibration_name;

  // Foot sensors: force [sensor units] = (raw - offset) * scale; contact above the threshold
  // (CORC: 100 raw units).
  SensorPdo foot_pdo;
  double foot_offset_raw = 0;           // raw units, default 0
  double foot_scale = 1.0;              // sensor units per raw unit, default 1
  double foot_contact_threshold = 100;  // raw units above the offset, default 100

  HandleConfig handle;
  ImuConfig imu;
  HeartbeatTiming heartbeat;
  StartupTiming startup;

  // A PDO missing for more than this many consecutive cycles is a fault (counted and reported
  // before that). Default 3.
  std::uint32_t max_missing_cycles = 3;

  static std::array<DriveMapping, kJoints> default_drives() {
    std::array<DriveMapping, kJoints> d{};
    d[1].sign = -1;
    d[3].sign = -1;
    return d;
  }

  // Throws std::invalid_argument "X2 'A': <field>: <reason> (got ...)" for a value out of range,
  // a node id used twice, a sign other than +-1, ...
  void validate() const;
};

// What a node is on the X2 (for messages and events).
enum class NodeRole : std::uint8_t { Master, Drive, StrainGauge, Foot, Handle, Imu, Unknown };
const char* to_string(NodeRole role);
const char* joint_name(int joint);  // "left hip", ...
const char* foot_name(int foot);    // "left foot", "right foot"

struct NodeInfo {
  NodeRole role = NodeRole::Unknown;
  int index = -1;  // joint 0..3 for drives and strain gauges, foot 0..1; -1 otherwise
};
NodeInfo node_info(const X2Config& config, NodeId node);
// "node 18 (strain gauge, left knee)"; allocates (messages only, never in a tick).
std::string describe_node(const X2Config& config, NodeId node);

}  // namespace exodyad::devices
