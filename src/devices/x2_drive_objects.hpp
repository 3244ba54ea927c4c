#pragma once
// Reading a node's PDO parameters back through SDO and telling how they differ from a layout:
// what start-up checks before it keeps a drive's factory mapping and after it wrote the compact
// one, and what probe shows. Blocking, start-up and probe only.
#include <cstdint>
#include <string>
#include <vector>

#include "canopen/pdo_config.hpp"
#include "canopen/sdo_client.hpp"
#include "devices/x2_layout.hpp"

namespace exodyad::devices {

// A PDO's communication (0x1400/0x1800 + n - 1: COB-ID, transmission type, event timer) and
// mapping (0x1600/0x1A00 + n - 1) parameters as read.
struct PdoParameters {
  canopen::PdoDirection direction = canopen::PdoDirection::Transmit;
  unsigned number = 1;
  bool readable = false;
  canopen::SdoResult failure;  // the first SDO that failed when !readable
  std::uint32_t cob_id = 0;    // sub 1 as read, valid bit (31) included
  std::uint8_t transmission_type = 0;
  std::uint16_t event_timer_ms = 0;    // sub 5 (0 when the node has none)
  std::vector<std::uint32_t> mapping;  // sub 1..n, n = sub 0

  bool valid() const { return readable && !(cob_id & canopen::pdo_cob::kInvalid); }
  std::uint16_t comm_index() const;
  std::uint16_t map_index() const;
};

PdoParameters read_pdo(canopen::SdoClient& sdo, NodeId node, canopen::PdoDirection direction,
                       unsigned number);

// "TPDO1 0x181 on every SYNC: 0x6041:00 (16 bits)"; "TPDO4 not valid (COB-ID 0x80000481)".
std::string describe(const PdoParameters& p);
std::string describe(const DrivePdo& p, NodeId node);
// "" when `read` is what `expected` says (an invalid PDO: only that it is invalid), else what
// differs: "COB-ID 0x80000383 (not valid), expected 0x383".
std::string pdo_difference(const PdoParameters& read, const DrivePdo& expected);

// "TPDO1" / "RPDO4".
std::string pdo_name(canopen::PdoDirection direction, unsigned number);

// Texts of the start-up's and probe's messages: "0x%0*X" with `digits` hex digits, and
// "0xIIII:SS name" for an object.
std::string hex(std::uint32_t v, int digits);
std::string object_label(std::uint16_t index, std::uint8_t sub, const char* name);

}  // namespace exodyad::devices
