#include "devices/x2_drive_objects.hpp"

#include <cstdio>

namespace exodyad::devices {

using canopen::PdoDirection;
using canopen::SdoResult;

std::string hex(std::uint32_t v, int digits) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%0*X", digits, v);
  return b;
}

std::string object_label(std::uint16_t index, std::uint8_t sub, const char* name) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%04X:%02X ", index, sub);
  return b + std::string(name);
}

namespace {

std::string type_text(std::uint8_t t) {
  if (t == 1) return "on every SYNC";
  if (canopen::transmission::synchronous(t))
    return t == 0 ? "synchronous, acyclic" : "every " + std::to_string(t) + " SYNCs";
  return "event-driven (" + hex(t, 2) + ")";
}

std::string entry_text(std::uint32_t raw) {
  const canopen::PdoEntry e = canopen::PdoEntry::from_value(raw);
  char b[40];
  std::snprintf(b, sizeof b, "0x%04X:%02X (%u bits)", e.index, e.sub, unsigned{e.bits});
  return b;
}

std::string mapping_text(const std::vector<std::uint32_t>& entries) {
  std::string s;
  for (std::uint32_t e : entries) s += (s.empty() ? "" : ", ") + entry_text(e);
  return s.empty() ? "nothing mapped" : s;
}

}  // namespace

std::string pdo_name(PdoDirection direction, unsigned number) {
  return (direction == PdoDirection::Transmit ? "TPDO" : "RPDO") + std::to_string(number);
}

std::uint16_t PdoParameters::comm_index() const {
  return static_cast<std::uint16_t>((direction == PdoDirection::Transmit ? 0x1800 : 0x1400) +
                                    number - 1);
}
std::uint16_t PdoParameters::map_index() const {
  return static_cast<std::uint16_t>(comm_index() + 0x200);
}

PdoParameters read_pdo(canopen::SdoClient& sdo, NodeId node, PdoDirection direction,
                       unsigned number) {
  PdoParameters p;
  p.direction = direction;
  p.number = number;
  const auto fail = [&](const SdoResult& r) {
    p.readable = false;
    p.failure = r;
    return p;
  };
  SdoResult r = sdo.read(node, p.comm_index(), 1, p.cob_id);
  if (!r.ok()) return fail(r);
  if (r = sdo.read(node, p.comm_index(), 2, p.transmission_type); !r.ok()) return fail(r);
  // The event timer is optional in CiA 301: a node without sub 5 has none.
  if (!sdo.read(node, p.comm_index(), 5, p.event_timer_ms).ok()) p.event_timer_ms = 0;
  std::uint8_t n = 0;
  if (r = sdo.read(node, p.map_index(), 0, n); !r.ok()) return fail(r);
  for (std::uint8_t s = 1; s <= n && s <= canopen::PdoMapping::kMaxEntries; ++s) {
    std::uint32_t e = 0;
    if (r = sdo.read(node, p.map_index(), s, e); !r.ok()) return fail(r);
    p.mapping.push_back(e);
  }
  p.readable = true;
  return p;
}

std::string describe(const PdoParameters& p) {
  const std::string name = pdo_name(p.direction, p.number);
  if (!p.readable) return name + " not readable: " + p.failure.text();
  if (!p.valid()) return name + " not valid (COB-ID " + hex(p.cob_id, 8) + ")";
  std::string s = name + " " + hex(p.cob_id & canopen::pdo_cob::kIdMask, 3) + " " +
                  type_text(p.transmission_type);
  if (p.event_timer_ms && !canopen::transmission::synchronous(p.transmission_type))
    s += " or every " + std::to_string(p.event_timer_ms) + " ms";
  return s + ": " + mapping_text(p.mapping);
}

std::string describe(const DrivePdo& p, NodeId) {
  const std::string name = pdo_name(p.direction, p.number);
  if (!p.valid) return name + " not valid";
  std::vector<std::uint32_t> entries;
  for (const canopen::PdoEntry& e : p.config.mapping.entries()) entries.push_back(e.value());
  return name + " " + hex(p.config.cob_id, 3) + " " + type_text(p.config.transmission_type) + ": " +
         mapping_text(entries);
}

std::string pdo_difference(const PdoParameters& read, const DrivePdo& expected) {
  if (!read.readable) return std::string("not readable: ") + read.failure.text();
  if (!expected.valid)
    return read.valid() ? "valid (COB-ID " + hex(read.cob_id, 8) + "), expected not valid" : "";
  if (!read.valid()) return "not valid (COB-ID " + hex(read.cob_id, 8) + "), expected valid";
  std::string d;
  const auto add = [&d](const std::string& s) { d += (d.empty() ? "" : "; ") + s; };
  const std::uint32_t id = read.cob_id & canopen::pdo_cob::kIdMask;
  if (id != expected.config.cob_id)
    add("COB-ID " + hex(id, 3) + ", expected " + hex(expected.config.cob_id, 3));
  if (read.transmission_type != expected.config.transmission_type)
    add("transmission type " + type_text(read.transmission_type) + ", expected " +
        type_text(expected.config.transmission_type));
  std::vector<std::uint32_t> want;
  for (const canopen::PdoEntry& e : expected.config.mapping.entries()) want.push_back(e.value());
  if (read.mapping != want)
    add("maps " + mapping_text(read.mapping) + ", expected " + mapping_text(want));
  return d;
}

}  // namespace exodyad::devices
