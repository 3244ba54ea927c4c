#include "canopen/slave_pdo.hpp"

#include <cstdio>
#include <stdexcept>
#include <string>

namespace exodyad::canopen {

namespace {

constexpr std::uint16_t kRpdoComm = 0x1400, kRpdoMap = 0x1600;
constexpr std::uint16_t kTpdoComm = 0x1800, kTpdoMap = 0x1A00;

// CAN ids CiA 301 (7.3.5) reserves for NMT, SYNC/EMCY, SDO, NMT error
// control and LSS: no PDO may use them.
bool restricted_id(std::uint32_t id) {
  return id == 0x000 || (id >= 0x001 && id <= 0x07F) || (id >= 0x101 && id <= 0x180) ||
         (id >= 0x581 && id <= 0x5FF) || (id >= 0x601 && id <= 0x67F) ||
         (id >= 0x6E0 && id <= 0x6FF) || (id >= 0x701 && id <= 0x7FF);
}

bool type_allowed(std::uint8_t t) {
  return transmission::synchronous(t) || t == transmission::kEventManufacturer ||
         t == transmission::kEventProfile;
}

std::string pdo_name(SlavePdos::Direction dir, unsigned number) {
  return std::string(dir == SlavePdos::Direction::Receive ? "RPDO " : "TPDO ") +
         std::to_string(number);
}

}  // namespace

void SlavePdos::add_objects(ObjectDictionary& od, NodeId node, unsigned rpdos, unsigned tpdos) {
  if (rpdos > kMaxPdos || tpdos > kMaxPdos)
    throw std::invalid_argument("SlavePdos: at most 8 RPDOs and 8 TPDOs");
  for (unsigned dir = 0; dir < 2; ++dir) {
    const bool rx = dir == 0;
    for (unsigned i = 0; i < (rx ? rpdos : tpdos); ++i) {
      const auto comm = static_cast<std::uint16_t>((rx ? kRpdoComm : kTpdoComm) + i);
      const auto map = static_cast<std::uint16_t>((rx ? kRpdoMap : kTpdoMap) + i);
      const std::uint32_t cob =
          (i < 4 ? (rx ? cob::rpdo(i + 1, node) : cob::tpdo(i + 1, node)) : 0) | pdo_cob::kInvalid;
      od.add<std::uint8_t>(comm, 0, Access::Const, 5, "highest sub-index supported");
      od.add<std::uint32_t>(comm, 1, Access::RW, cob, "COB-ID used by PDO");
      od.add<std::uint8_t>(comm, 2, Access::RW, transmission::kEventProfile, "transmission type");
      if (!rx) od.add<std::uint16_t>(comm, 3, Access::RW, 0, "inhibit time");
      od.add<std::uint16_t>(comm, 5, Access::RW, 0, "event timer");
      od.add<std::uint8_t>(map, 0, Access::RW, 0, "number of mapped objects");
      od.set_range(map, 0, 0, PdoMapping::kMaxEntries);
      for (std::uint8_t s = 1; s <= PdoMapping::kMaxEntries; ++s)
        od.add<std::uint32_t>(map, s, Access::RW, 0, "mapped object");
    }
  }
}

SlavePdos::SlavePdos(ObjectDictionary& od, unsigned rpdos, unsigned tpdos)
    : od_(od), rpdos_(rpdos), tpdos_(tpdos) {
  if (rpdos > kMaxPdos || tpdos > kMaxPdos)
    throw std::invalid_argument("SlavePdos: at most 8 RPDOs and 8 TPDOs");
  for (unsigned i = 0; i < rpdos_; ++i) {
    rx_[i].comm = static_cast<std::uint16_t>(kRpdoComm + i);
    for (std::uint8_t s : {1, 2, 5}) od_.set_observer(rx_[i].comm, s, this);
    for (std::uint8_t s = 0; s <= PdoMapping::kMaxEntries; ++s)
      od_.set_observer(static_cast<std::uint16_t>(kRpdoMap + i), s, this);
  }
  for (unsigned i = 0; i < tpdos_; ++i) {
    tx_[i].comm = static_cast<std::uint16_t>(kTpdoComm + i);
    for (std::uint8_t s : {1, 2, 3, 5}) od_.set_observer(tx_[i].comm, s, this);
    for (std::uint8_t s = 0; s <= PdoMapping::kMaxEntries; ++s)
      od_.set_observer(static_cast<std::uint16_t>(kTpdoMap + i), s, this);
  }
  rebuild();
}

void SlavePdos::rebuild() {
  for (unsigned i = 0; i < rpdos_; ++i) {
    rx_[i].has_pending = rx_[i].deadline_armed = rx_[i].deadline_missed = false;
    load(rx_[i], Direction::Receive);
  }
  for (unsigned i = 0; i < tpdos_; ++i) {
    tx_[i].sync_count = 0;
    tx_[i].triggered = tx_[i].sent_once = false;
    load(tx_[i], Direction::Transmit);
  }
}

void SlavePdos::load(Pdo& p, Direction dir) {
  const bool rx = dir == Direction::Receive;
  const std::uint32_t cob = od_.get<std::uint32_t>(p.comm, 1);
  p.cob_id = cob & pdo_cob::kIdMask;
  p.type = od_.get<std::uint8_t>(p.comm, 2);
  p.inhibit =
      rx ? Duration::zero() : std::chrono::microseconds(100) * od_.get<std::uint16_t>(p.comm, 3);
  p.event = std::chrono::milliseconds(od_.get<std::uint16_t>(p.comm, 5));
  load_mapping(p, static_cast<std::uint16_t>(p.comm + 0x200));
  p.valid = !(cob & pdo_cob::kInvalid) && !p.mapping.empty();
}

void SlavePdos::load_mapping(Pdo& p, std::uint16_t map_index) {
  p.mapping = PdoMapping{};
  p.entries = {};
  const std::uint8_t n = od_.get<std::uint8_t>(map_index, 0);
  if (check_mapping(map_index, n) != SdoAbort::None) return;
  for (std::uint8_t s = 1; s <= n; ++s) {
    const PdoEntry e = PdoEntry::from_value(od_.get<std::uint32_t>(map_index, s));
    p.entries[p.mapping.size()] = od_.find(e.index, e.sub);
    p.mapping.add(e.index, e.sub, e.bits);
  }
}

SdoAbort SlavePdos::check_mapping(std::uint16_t map_index, std::uint8_t count) const {
  if (count > PdoMapping::kMaxEntries) return SdoAbort::PdoLength;
  unsigned bits = 0;
  for (std::uint8_t s = 1; s <= count; ++s) {
    const PdoEntry e = PdoEntry::from_value(od_.get<std::uint32_t>(map_index, s));
    const ObjectEntry* obj = od_.find(e.index, e.sub);
    if (!obj) return SdoAbort::NoObject;
    if (!obj->pdo_mappable || e.bits != 8 * type_size(obj->type)) return SdoAbort::NotMappable;
    bits += e.bits;
  }
  return bits > 64 ? SdoAbort::PdoLength : SdoAbort::None;
}

SlavePdos::Pdo* SlavePdos::pdo_for(std::uint16_t index, Direction& dir) {
  const unsigned base = index & 0xFE00;  // 0x1400, 0x1600, 0x1800, 0x1A00 blocks of 0x200
  const unsigned n = index & 0x01FF;
  if ((base == kRpdoComm || base == kRpdoMap) && n < rpdos_) {
    dir = Direction::Receive;
    return &rx_[n];
  }
  if ((base == kTpdoComm || base == kTpdoMap) && n < tpdos_) {
    dir = Direction::Transmit;
    return &tx_[n];
  }
  return nullptr;
}

SdoAbort SlavePdos::before_write(const ObjectEntry& entry, std::uint32_t raw) {
  Direction dir{};
  Pdo* p = pdo_for(entry.index, dir);
  if (!p) return SdoAbort::None;
  if (operational_ && !changes_in_operational_) return SdoAbort::DataDeviceState;
  const bool comm = entry.index == p->comm;
  const bool exists = !(od_.get<std::uint32_t>(p->comm, 1) & pdo_cob::kInvalid);
  if (comm) {
    if (entry.sub == 1) {
      const bool make_valid = !(raw & pdo_cob::kInvalid);
      if (!make_valid) return SdoAbort::None;
      // Bits 0..29 may not change while the PDO exists (CiA 301 7.5.2.35).
      if (exists && (raw & pdo_cob::kIdMask) != p->cob_id) return SdoAbort::ValueInvalid;
      if ((raw & pdo_cob::kExtended) || (raw & pdo_cob::kIdMask) > 0x7FF ||
          restricted_id(raw & pdo_cob::kIdMask))
        return SdoAbort::ValueInvalid;
      return SdoAbort::None;
    }
    if (entry.sub == 2 && !type_allowed(static_cast<std::uint8_t>(raw)))
      return SdoAbort::ValueInvalid;
    return SdoAbort::None;
  }
  // Mapping: only while the PDO does not exist (bit 31 set), entries only while sub 0 is 0 (the
  // CiA 301 mapping procedure). CiA 301 names no abort code for a step out of order; the CiA
  // conformance test (DSP 310, as CANopenNode's pull request 44 reports it) and the Copley
  // drives of the X2 (canopen-python's pull request 3: "the drives return SDO abort message
  // 0x06010000") answer 0x06010000 "unsupported access".
  if (exists) return SdoAbort::UnsupportedAccess;
  if (entry.sub == 0) return check_mapping(entry.index, static_cast<std::uint8_t>(raw));
  if (od_.get<std::uint8_t>(entry.index, 0) != 0) return SdoAbort::UnsupportedAccess;
  if (raw == 0) return SdoAbort::None;
  const PdoEntry e = PdoEntry::from_value(raw);
  const ObjectEntry* obj = od_.find(e.index, e.sub);
  if (!obj) return od_.has_index(e.index) ? SdoAbort::NoSubIndex : SdoAbort::NoObject;
  if (!obj->pdo_mappable || e.bits != 8 * type_size(obj->type)) return SdoAbort::NotMappable;
  return SdoAbort::None;
}

void SlavePdos::after_write(const ObjectEntry& entry) {
  Direction dir{};
  if (Pdo* p = pdo_for(entry.index, dir)) {
    load(*p, dir);
    if (entry.index == p->comm && entry.sub == 1) {
      p->has_pending = p->deadline_armed = p->deadline_missed = false;
      p->sync_count = 0;
      p->sent_once = false;
    }
  }
}

void SlavePdos::set_default(Direction dir, unsigned number, const PdoConfig& config) {
  const bool rx = dir == Direction::Receive;
  const std::string what = pdo_name(dir, number);
  if (number < 1 || number > (rx ? rpdos_ : tpdos_))
    throw std::invalid_argument(what + ": this node has no such PDO");
  if (!type_allowed(config.transmission_type))
    throw std::invalid_argument(what + ": transmission type " +
                                std::to_string(config.transmission_type) + " not supported");
  if (config.cob_id > 0x7FF || restricted_id(config.cob_id))
    throw std::invalid_argument(what + ": COB-ID not usable for a PDO");
  for (const PdoEntry& e : config.mapping.entries()) {
    const ObjectEntry* obj = od_.find(e.index, e.sub);
    char buf[40];
    std::snprintf(buf, sizeof buf, " object 0x%04X:%02X", e.index, e.sub);
    if (!obj) throw std::invalid_argument(what + buf + " does not exist");
    if (!obj->pdo_mappable) throw std::invalid_argument(what + buf + " is not PDO-mappable");
    if (e.bits != 8 * type_size(obj->type))
      throw std::invalid_argument(what + buf + " is " + to_string(obj->type) + ", mapped with " +
                                  std::to_string(e.bits) + " bits");
  }
  const auto comm = static_cast<std::uint16_t>((rx ? kRpdoComm : kTpdoComm) + number - 1);
  const auto map = static_cast<std::uint16_t>(comm + 0x200);
  const auto put = [&](std::uint16_t index, std::uint8_t sub, std::uint32_t raw) {
    ObjectEntry& e = od_.at(index, sub);
    e.raw = e.default_raw = raw;
  };
  put(comm, 1, config.cob_id);
  put(comm, 2, config.transmission_type);
  if (!rx && config.inhibit_time_100us) put(comm, 3, *config.inhibit_time_100us);
  if (config.event_time_ms) put(comm, 5, *config.event_time_ms);
  put(map, 0, static_cast<std::uint32_t>(config.mapping.size()));
  for (std::uint8_t s = 1; s <= PdoMapping::kMaxEntries; ++s)
    put(map, s, s <= config.mapping.size() ? config.mapping[s - 1].value() : 0);
  load(rx ? rx_[number - 1] : tx_[number - 1], dir);
}

bool SlavePdos::on_rpdo(const can::Frame& f, Time now, bool& length_error) {
  length_error = false;
  if (f.extended) return false;
  for (unsigned i = 0; i < rpdos_; ++i) {
    Pdo& p = rx_[i];
    if (!p.valid || f.id != p.cob_id) continue;
    if (f.rtr) return true;
    PdoValues v;
    if (!decode_pdo(p.mapping, f, v)) {
      length_error = true;
      return true;
    }
    p.last_rx = now;
    p.deadline_armed = p.event > Duration::zero();
    p.deadline_missed = false;
    if (transmission::synchronous(p.type)) {
      p.pending = v;
      p.has_pending = true;
    } else {
      for (std::size_t k = 0; k < p.mapping.size(); ++k) od_.write_from_pdo(*p.entries[k], v[k]);
    }
    return true;
  }
  return false;
}

void SlavePdos::apply_sync_rpdos() {
  for (unsigned i = 0; i < rpdos_; ++i) {
    Pdo& p = rx_[i];
    if (!p.has_pending) continue;
    p.has_pending = false;
    for (std::size_t k = 0; k < p.mapping.size(); ++k)
      od_.write_from_pdo(*p.entries[k], p.pending[k]);
  }
}

void SlavePdos::sample(const Pdo& p, PdoValues& v) const {
  for (std::size_t k = 0; k < p.mapping.size(); ++k) v[k] = p.entries[k]->raw;
}

void SlavePdos::send(Pdo& p, Time now, FrameOutput& out) {
  PdoValues v{};
  sample(p, v);
  can::Frame f;
  encode_pdo(p.cob_id, p.mapping, v, f);
  out.send(f);
  p.last_tx = now;
  p.last_values = v;
  p.sent_once = true;
  p.triggered = false;
}

void SlavePdos::send_sync_tpdos(Time now, FrameOutput& out) {
  for (unsigned i = 0; i < tpdos_; ++i) {
    Pdo& p = tx_[i];
    if (!p.valid || !transmission::synchronous(p.type)) continue;
    if (p.type == transmission::kSyncAcyclic) {
      if (p.triggered) send(p, now, out);
    } else if (++p.sync_count >= p.type) {
      p.sync_count = 0;
      send(p, now, out);
    }
  }
}

unsigned SlavePdos::poll(Time now, FrameOutput& out) {
  for (unsigned i = 0; i < tpdos_; ++i) {
    Pdo& p = tx_[i];
    if (!p.valid || transmission::synchronous(p.type)) continue;
    if (p.sent_once && now - p.last_tx < p.inhibit) continue;
    PdoValues v{};
    sample(p, v);
    const bool changed = !p.sent_once || p.triggered || v != p.last_values;
    const bool timer = p.event > Duration::zero() && now - p.last_tx >= p.event;
    if (changed || timer) send(p, now, out);
  }
  unsigned missed = 0;
  for (unsigned i = 0; i < rpdos_; ++i) {
    Pdo& p = rx_[i];
    if (!p.valid || !p.deadline_armed || p.deadline_missed) continue;
    if (now - p.last_rx > p.event) {
      p.deadline_missed = true;
      ++missed;
    }
  }
  return missed;
}

void SlavePdos::trigger(unsigned tpdo) {
  if (tpdo < 1 || tpdo > tpdos_) throw std::invalid_argument("SlavePdos::trigger: no such TPDO");
  tx_[tpdo - 1].triggered = true;
}

}  // namespace exodyad::canopen
