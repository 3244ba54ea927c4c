#pragma once
// What X2Device produces each tick (the reading, SI) and what it reports to the engine's
// supervisor (events). Fixed-size, no allocation.
#include <array>
#include <cstddef>
#include <cstdint>

#include "can/bus.hpp"
#include "canopen/cia402.hpp"
#include "canopen/types.hpp"
#include "devices/x2_config.hpp"

namespace exodyad::devices {

// The periodic frames the master expects from one X2 each cycle (bits of the missing mask).
enum PdoSlot : int {
  kSlotDriveStatus = 0,    // + joint: TPDO1 statusword + torque actual
  kSlotDrivePosition = 4,  // + joint: TPDO2 position + velocity actual
  kSlotStrain = 8,         // + joint
  kSlotFoot = 12,          // + foot
  kSlotHandle = 14,
  kSlotImu = 15,  // the complete IMU reply
  kPdoSlots = 16,
};
const char* slot_name(int slot);  // "drive status, left hip", ...

struct X2Reading {
  std::uint64_t cycle = 0;  // SYNCs sent since start-up
  canopen::Time time{};     // the tick's time (engine clock)

  // Joints, SI, anatomical (flexion positive), [L hip, L knee, R hip, R knee].
  std::array<double, kJoints> q{};                 // rad
  std::array<double, kJoints> qd{};                // rad/s
  std::array<double, kJoints> tau_motor{};         // Nm, the drives' torque actual
  std::array<double, kJoints> tau_strain{};        // Nm, calibrated with the zeroed offsets
  std::array<std::int32_t, kJoints> strain_raw{};  // raw units (the first int32 of the TPDO)
  std::array<std::int32_t, kJoints> position_counts{};

  // Drives.
  std::array<std::uint16_t, kJoints> statusword{};
  std::array<canopen::Cia402State, kJoints> drive_state{
      canopen::Cia402State::Unknown, canopen::Cia402State::Unknown, canopen::Cia402State::Unknown,
      canopen::Cia402State::Unknown};
  bool all_operation_enabled = false;
  bool any_drive_fault = false;

  // Feet, [left, right].
  std::array<double, kFeet> foot_force{};  // sensor units ((raw - offset) * scale)
  std::array<bool, kFeet> foot_contact{};

  // Backpack IMU (technaid_imu.hpp): the quaternion rotates IMU-frame vectors into a world frame
  // with z up (control/imu.hpp), w first here (Eigen's constructor order); gyro rad/s.
  std::array<double, 4> imu_quaternion_wxyz{1, 0, 0, 0};
  std::array<double, 3> imu_gyro{};

  // Handle: pressed per button (red, blue, yellow, green).
  std::array<bool, kButtons> buttons{};
  bool dead_man_held = true;   // true when no dead-man switch is configured
  bool estop_pressed = false;  // false when no e-stop is configured

  // Freshness. A slot whose frame did not arrive this cycle keeps its last value: the mask says
  // which, and the engine must not use those silently (docs/decisions.md, lost samples).
  std::uint32_t expected_mask = 0;  // bit per PdoSlot the configuration expects
  std::uint32_t missing_mask = 0;   // expected but not received this cycle
  std::array<std::uint32_t, kPdoSlots> consecutive_missing{};
  std::uint32_t max_consecutive_missing = 0;
  bool missing_fault = false;       // some slot missing for more than max_missing_cycles
  std::uint64_t missing_total = 0;  // slot-cycles missed since start-up

  can::BusState bus_state = can::BusState::ErrorActive;
  can::BusState imu_bus_state = can::BusState::ErrorActive;
  std::uint32_t send_failures = 0;  // frames the bus refused in the last write()

  bool fresh(int slot) const {
    return (expected_mask >> slot & 1u) && !(missing_mask >> slot & 1u);
  }
};

enum class X2EventKind : std::uint8_t {
  NodeBooted,     // boot-up of a node after start-up: it reset (a fault)
  HeartbeatLost,  // node silent beyond HeartbeatTiming::master_consumer_ms
  HeartbeatResumed,
  NmtStateChanged,  // value = canopen::NmtState the node reports
  Emergency,        // code (text: canopen::emcy_code_text), error_register, vendor
  EmergencyReset,
  DriveStateChanged,       // value = canopen::Cia402State
  DriveFault,              // statusword says Fault or Fault reaction active
  DriveUnknownStatusword,  // value = the statusword
  DriveTransitionTimeout,  // value = canopen::Cia402Transition
  DriveUnexpectedState,    // value = canopen::Cia402State
  DriveTargetReached,      // value = canopen::Cia402State
  PdoLengthError,          // value = COB-ID
  PdoMissingFault,         // value = PdoSlot; missing for more than max_missing_cycles
  PdoRecovered,            // value = PdoSlot; arrived again after a PdoMissingFault
  BusStateChanged,         // channel, bus_state
  ImuMalformed,            // an IMU reply longer than expected
};
const char* to_string(X2EventKind kind);

struct X2Event {
  canopen::Time time{};
  X2EventKind kind = X2EventKind::NodeBooted;
  NodeRole role = NodeRole::Unknown;
  int index = -1;  // joint or foot (NodeInfo::index)
  NodeId node = 0;
  std::uint16_t code = 0;  // EMCY error code
  std::uint8_t error_register = 0;
  std::array<std::uint8_t, 5> vendor{};
  std::uint32_t value = 0;
  std::uint8_t channel = 0;  // 0 main, 1 IMU (BusStateChanged)
  can::BusState bus_state = can::BusState::ErrorActive;
};

// Fixed ring; when full the newest event is dropped and counted.
using X2EventQueue = canopen::FixedEventQueue<X2Event, 256>;

}  // namespace exodyad::devices
