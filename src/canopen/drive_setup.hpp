#pragma once
// Start-up of a CiA 402 drive through SDO, in pre-operational, before any
// tick: compact PDO layout, heartbeat production and supervision of the
// master (0x1016, so the drive reaches its fault reaction by itself when the
// master dies), quick stop option, torque limit, mode of operation verified
// through 0x6061. It never starts the node (NMT) and never enables the drive:
// that is the engine's explicit decision (Cia402Drive::request).
#include <cstdint>
#include <optional>

#include "canopen/cia402.hpp"
#include "canopen/pdo.hpp"
#include "canopen/pdo_config.hpp"
#include "canopen/sdo_client.hpp"

namespace exodyad::canopen {

// Three frames per drive and tick (docs/decisions.md; objects from CiA
// 402): TPDO1 statusword + torque actual (4 bytes), TPDO2 position +
// velocity actual (8 bytes), both on every SYNC; RPDO1 controlword + target
// torque (4 bytes), type 0xFF as in CORC: applied on arrival, no extra period
// of latency (use 1 to apply it at the next SYNC instead).
struct DrivePdoLayout {
  PdoConfig status_torque;      // TPDO1
  PdoConfig position_velocity;  // TPDO2
  PdoConfig command;            // RPDO1
};
DrivePdoLayout compact_drive_layout(NodeId node);

struct DriveSetup {
  NodeId node = 1;
  NodeId master = 80;
  std::uint16_t heartbeat_producer_ms = 50;         // the drive's own (0x1017)
  std::uint16_t master_heartbeat_timeout_ms = 250;  // 0x1016:1; 0 = no supervision
  ModeOfOperation mode = ModeOfOperation::CyclicSyncTorque;
  std::optional<std::int16_t> quick_stop_option;  // 0x605A
  std::optional<std::uint16_t> max_torque;        // 0x6072, per mille of rated torque
  DrivePdoLayout pdos;
  bool disable_other_pdos = true;  // PDOs 1..4 not in the layout are invalidated
  Duration mode_timeout = std::chrono::milliseconds(200);
};

// Writes 0x6060 and reads 0x6061 until it shows the mode (wall clock, start-up
// only); VerifyFailed if it does not within `timeout`.
SdoResult set_mode_of_operation(SdoClient& sdo, NodeId node, ModeOfOperation mode,
                                Duration timeout);
// The whole sequence; stops at the first failure and returns it.
SdoResult configure_drive(SdoClient& sdo, const DriveSetup& setup);

}  // namespace exodyad::canopen
