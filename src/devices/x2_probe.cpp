// The probe's scan: interface, traffic, nodes, IMU. Every object is read by an SDO upload; the
// only frames sent are those uploads' requests and one IMU poll (raw CAN, which the IMU answers
// without changing anything).
#include "devices/x2_probe.hpp"

#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <thread>

#include "canopen/cia402.hpp"
#include "canopen/heartbeat.hpp"
#include "canopen/nmt.hpp"
#include "canopen/sdo_client.hpp"
#include "devices/technaid_imu.hpp"
#include "devices/units.hpp"
#include "devices/x2_drive_objects.hpp"
#include "devices/x2_layout.hpp"

namespace exodyad::devices {

namespace cia402 = canopen::cia402;
using canopen::SdoResult;
using V = ProbeVerdict;

const char* to_string(ProbeVerdict v) {
  switch (v) {
    case V::Matches:
      return "matches";
    case V::Differs:
      return "differs";
    case V::NotReadable:
      return "not readable";
    case V::Info:
      break;
  }
  return "info";
}

int ProbeReport::count(ProbeVerdict v) const {
  int n = 0;
  for (const ProbeLine& l : lines) n += l.verdict == v;
  return n;
}

int ProbeReport::differences() const {
  int n = 0;
  for (const ProbeLine& l : lines)
    n += l.verdict == V::Differs || (l.verdict == V::NotReadable && !l.expected.empty());
  return n;
}

namespace {

std::string ms(unsigned v) { return std::to_string(v) + " ms"; }

std::string consumer_text(std::uint32_t v) {
  const unsigned node = (v >> 16) & 0xFF, t = v & 0xFFFF;
  if (node == 0 || t == 0) return "off (" + hex(v, 8) + ")";
  return "node " + std::to_string(node) + " within " + ms(t);
}

struct Traffic {
  std::uint64_t frames = 0;
  std::uint8_t dlc = 0;
};

class Scan {
 public:
  Scan(const X2Config& hw, can::Bus& bus, const ProbeOptions& o, ProbeReport& r)
      : hw_(hw), bus_(bus), sdo_(bus, o.sdo_timeout), report_(r) {
    sdo_.set_frame_handler([this](const can::Frame& f) { seen(f); });
  }

  void seen(const can::Frame& f) {
    if (f.extended) return;
    Traffic& t = traffic_[f.id];
    ++t.frames;
    t.dlc = f.dlc;
    NodeId node;
    canopen::NmtState state;
    if (canopen::decode_heartbeat(f, node, state)) {
      nmt_[node] = state;
      ++beats_[node];
    }
  }

  void listen(std::chrono::milliseconds how_long) {
    const auto deadline = can::Clock::now() + how_long;
    can::Frame f;
    for (;;) {
      const can::ReceiveStatus s = bus_.receive(f, deadline);
      if (s == can::ReceiveStatus::Frame) {
        seen(f);
        continue;
      }
      if (s == can::ReceiveStatus::Down) std::this_thread::sleep_until(deadline);
      break;
    }
    const double secs = std::chrono::duration<double>(how_long).count();
    if (traffic_.empty())
      add(std::string(bus_.name()), "unprompted frames", "none in " + fmt(secs, 1) + " s", "",
          V::Info);
    for (const auto& [id, t] : traffic_)
      add(std::string(bus_.name()), "unprompted " + hex(id, 3) + " (" + cob_meaning(id) + ")",
          std::to_string(t.frames) + " frames of " + std::to_string(t.dlc) + " bytes, " +
              fmt(t.frames / secs, 0) + " /s",
          "", V::Info);
  }

  void add(std::string where, std::string object, std::string read, std::string expected, V v,
           bool run_writes = false) {
    report_.lines.push_back(
        {std::move(where), std::move(object), std::move(read), std::move(expected), v, run_writes});
  }
  // Compare a value with what is expected of it.
  void judge(const std::string& where, const std::string& object, const std::string& read,
             const std::string& expected, bool equal, bool run_writes) {
    add(where, object, read, expected + (run_writes && !equal ? " (run writes it)" : ""),
        equal ? V::Matches : V::Differs, run_writes);
  }

  template <class T>
  std::optional<T> read(NodeId node, std::uint16_t index, std::uint8_t sub, const char* name,
                        const std::string& expected = "") {
    T v{};
    const SdoResult r = sdo_.read(node, index, sub, v);
    if (r.ok()) return v;
    add(where(node), object_label(index, sub, name), r.text(), expected, V::NotReadable);
    return std::nullopt;
  }

  // The CiA 301 objects every node has; false when the node answers no SDO at all.
  bool common(NodeId node, bool heartbeat_written) {
    std::uint32_t type = 0;
    const SdoResult r = sdo_.read(node, 0x1000, 0, type);
    if (r.status == SdoResult::Status::Timeout || r.status == SdoResult::Status::SendFailed) {
      add(where(node), "SDO", std::string(r.text()), "an answer", V::NotReadable);
      report_.silent_nodes.push_back(node);
      return false;
    }
    const auto state = nmt_.find(node);
    add(where(node), "NMT state (heartbeat)",
        state == nmt_.end() ? "no heartbeat seen"
                            : std::string(canopen::to_string(state->second)) + ", " +
                                  std::to_string(beats_[node]) + " heartbeats",
        "", V::Info);
    if (r.ok())
      add(where(node), object_label(0x1000, 0, "device type"),
          hex(type, 8) + " (CiA " + std::to_string(type & 0xFFFF) + ")", "", V::Info);
    else
      add(where(node), object_label(0x1000, 0, "device type"), r.text(), "", V::NotReadable);
    static constexpr const char* kIdentity[] = {"vendor-ID", "product code", "revision number",
                                                "serial number"};
    for (std::uint8_t s = 1; s <= 4; ++s)
      if (auto v = read<std::uint32_t>(node, 0x1018, s, kIdentity[s - 1]))
        add(where(node), object_label(0x1018, s, kIdentity[s - 1]), hex(*v, 8), "", V::Info);
    if (auto v = read<std::uint8_t>(node, 0x1001, 0, "error register"))
      judge(where(node), object_label(0x1001, 0, "error register"), hex(*v, 2), "0x00 (no error)",
            *v == 0, false);
    if (auto n = read<std::uint8_t>(node, 0x1003, 0, "number of errors")) {
      add(where(node), object_label(0x1003, 0, "number of errors"), std::to_string(*n), "",
          V::Info);
      for (std::uint8_t s = 1; s <= *n && s <= 8; ++s)
        if (auto e = read<std::uint32_t>(node, 0x1003, s, "standard error field"))
          add(where(node), object_label(0x1003, s, "standard error field"), hex(*e, 8), "",
              V::Info);
    }
    if (auto v = read<std::uint16_t>(node, 0x1017, 0, "producer heartbeat time"))
      judge(where(node), object_label(0x1017, 0, "producer heartbeat time"), ms(*v),
            heartbeat_written ? ms(hw_.heartbeat.node_period_ms) : ms(*v),
            !heartbeat_written || *v == hw_.heartbeat.node_period_ms, heartbeat_written);
    return true;
  }

  void drive(int j) {
    const NodeId n = hw_.drive_nodes[j];
    if (!common(n, true)) return;
    const std::string w = where(n);
    const DriveSetup& s = hw_.drive_setup;
    if (auto v = read<std::uint32_t>(n, 0x1016, 1, "consumer heartbeat time")) {
      const std::uint32_t want =
          hw_.heartbeat.drive_consumer_ms
              ? canopen::heartbeat_consumer_entry(hw_.master_node, hw_.heartbeat.drive_consumer_ms)
              : *v;
      judge(w, object_label(0x1016, 1, "consumer heartbeat time"), consumer_text(*v),
            consumer_text(want), *v == want, true);
    }
    const canopen::ModeOfOperation mode = mode_of_operation(s.drive_mode);
    if (auto v = read<std::uint32_t>(n, cia402::kSupportedModes, 0, "supported drive modes")) {
      judge(w, object_label(cia402::kSupportedModes, 0, "supported drive modes"),
            hex(*v, 8) + ": " + canopen::supported_modes_text(*v),
            std::string("lists ") + canopen::to_string(mode) + " (drive_mode \"" +
                to_string(s.drive_mode) + "\")",
            (*v & canopen::supported_mode_bit(mode)) != 0, false);
    }
    if (auto v = read<std::int8_t>(n, cia402::kModesDisplay, 0, "modes of operation display"))
      judge(w, object_label(cia402::kModesDisplay, 0, "modes of operation display"),
            std::to_string(*v), std::to_string(static_cast<int>(mode)),
            *v == static_cast<int>(mode), true);
    const auto rated =
        static_cast<std::uint32_t>(std::lround(hw_.drives[j].motor_rated_torque * 1000));
    if (auto v = read<std::uint32_t>(n, cia402::kMotorRatedTorque, 0, "motor rated torque"))
      judge(w, object_label(cia402::kMotorRatedTorque, 0, "motor rated torque"),
            std::to_string(*v) + " mNm", std::to_string(rated) + " mNm (drives.motor_rated_torque)",
            *v == rated, false);
    if (auto v = read<std::uint16_t>(n, cia402::kMaxTorque, 0, "max torque")) {
      const std::uint16_t want = hw_.drive_torque_limit > 0
                                     ? nm_to_torque_limit(hw_.drive_torque_limit, hw_.drives[j])
                                     : *v;
      judge(w, object_label(cia402::kMaxTorque, 0, "max torque"),
            std::to_string(*v) + " per mille (" + fmt(*v * hw_.drives[j].torque_unit(), 1) + " Nm)",
            std::to_string(want) + " per mille", *v == want, true);
    }
    if (auto v = read<std::int32_t>(n, cia402::kPositionActual, 0, "position actual value"))
      add(w, object_label(cia402::kPositionActual, 0, "position actual value"),
          std::to_string(*v) + " counts (" +
              fmt(counts_to_rad(*v, hw_.drives[j]) * 180 / std::numbers::pi, 1) + " deg)",
          "", V::Info);
    if (auto v = read<std::int16_t>(n, cia402::kAbortConnectionOption, 0,
                                    "abort connection option code")) {
      const std::string got = std::to_string(*v) + " (" + canopen::abort_connection_text(*v) + ")";
      if (s.abort_connection_option >= 0)
        judge(w, object_label(cia402::kAbortConnectionOption, 0, "abort connection option code"),
              got, std::to_string(s.abort_connection_option), *v == s.abort_connection_option,
              true);
      else
        judge(w, object_label(cia402::kAbortConnectionOption, 0, "abort connection option code"),
              got, "not 0 (kept)", *v != 0, false);
    }
    if (auto v = read<std::int16_t>(n, cia402::kQuickStopOption, 0, "quick stop option code"))
      judge(w, object_label(cia402::kQuickStopOption, 0, "quick stop option code"),
            std::to_string(*v),
            hw_.quick_stop_option >= 0 ? std::to_string(hw_.quick_stop_option) : std::to_string(*v),
            hw_.quick_stop_option < 0 || *v == hw_.quick_stop_option, true);
    for (const DrivePdo& p : drive_layout(s.pdo_layout, n)) {
      const PdoParameters got = read_pdo(sdo_, n, p.direction, p.number);
      const std::string diff = pdo_difference(got, p);
      const std::string name = pdo_name(p.direction, p.number) + " (" + hex(got.comm_index(), 4) +
                               "/" + hex(got.map_index(), 4) + ")";
      const bool written = s.pdo_layout == PdoLayout::Compact;
      if (!got.readable)
        add(w, name, got.failure.text(), describe(p, n), V::NotReadable);
      else
        judge(w, name, describe(got), describe(p, n), diff.empty(), written);
    }
  }

  void sensor(NodeId n, const canopen::PdoConfig& expected, bool configured) {
    if (!common(n, configured)) return;
    const PdoParameters got = read_pdo(sdo_, n, canopen::PdoDirection::Transmit, 1);
    DrivePdo want;
    want.config = expected;
    const std::string name = "TPDO1 (0x1800/0x1A00)";
    if (!got.readable) {
      add(where(n), name, got.failure.text(), describe(want, n), V::NotReadable);
      return;
    }
    if (configured) {
      judge(where(n), name, describe(got), describe(want, n), pdo_difference(got, want).empty(),
            true);
      return;
    }
    // Kept as it is: run receives it as it comes, so what matters is its id and its length.
    unsigned bits = 0;
    for (std::uint32_t e : got.mapping) bits += e & 0xFF;
    const bool ok = got.valid() && (got.cob_id & canopen::pdo_cob::kIdMask) == expected.cob_id &&
                    bits == 8 * expected.mapping.bytes();
    judge(where(n), name, describe(got),
          hex(expected.cob_id, 3) + " with " + std::to_string(expected.mapping.bytes()) + " bytes",
          ok, false);
  }

  std::string where(NodeId node) const { return describe_node(hw_, node); }

  static std::string fmt(double v, int digits) {
    char b[32];
    std::snprintf(b, sizeof b, "%.*f", digits, v);
    return b;
  }

  std::string cob_meaning(std::uint32_t id) const {
    if (id == 0) return "NMT";
    if (id == 0x80) return "SYNC";
    const NodeId node = static_cast<NodeId>(id & 0x7F);
    const unsigned fn = id & 0x780;
    static const std::map<unsigned, const char*> kFunctions = {
        {0x080, "EMCY"},  {0x180, "TPDO1"},      {0x200, "RPDO1"},       {0x280, "TPDO2"},
        {0x300, "RPDO2"}, {0x380, "TPDO3"},      {0x400, "RPDO3"},       {0x480, "TPDO4"},
        {0x500, "RPDO4"}, {0x580, "SDO answer"}, {0x600, "SDO request"}, {0x700, "heartbeat"}};
    const auto f = kFunctions.find(fn);
    if (f == kFunctions.end() || node == 0) return "not of the predefined connection set";
    return std::string(f->second) + " of " + describe_node(hw_, node);
  }

 private:
  const X2Config& hw_;
  can::Bus& bus_;
  canopen::SdoClient sdo_;
  ProbeReport& report_;
  std::map<std::uint32_t, Traffic> traffic_;
  std::map<NodeId, canopen::NmtState> nmt_;
  std::map<NodeId, std::uint64_t> beats_;
};

void interface_lines(Scan& s, const std::string& name, const can::Bus& bus,
                     const std::optional<can::ControllerInfo>& info, std::uint32_t bitrate) {
  s.add(name, "bus state (this socket)", can::to_string(bus.state()), "", V::Info);
  if (!info) {
    s.add(name, "bit rate", "unknown (no CAN netlink data: vcan or simulated)",
          std::to_string(bitrate) + " bit/s", V::Info);
    return;
  }
  if (info->state)
    s.judge(name, "controller state", can::to_string(*info->state), "error active",
            *info->state == can::BusState::ErrorActive, false);
  s.judge(name, "bit rate", std::to_string(info->bitrate) + " bit/s",
          std::to_string(bitrate) + " bit/s (bitrate)", info->bitrate == bitrate, false);
  if (info->tx_errors && info->rx_errors)
    s.add(name, "error counters",
          "TEC " + std::to_string(*info->tx_errors) + ", REC " + std::to_string(*info->rx_errors),
          "", V::Info);
}

void imu_lines(Scan& s, const ImuConfig& c, can::Bus& bus) {
  technaid::ReplyAssembler reply(c);
  reply.begin_cycle();
  const auto deadline = can::Clock::now() + std::chrono::milliseconds(c.reply_timeout_ms);
  const std::string what =
      "poll on " + hex(c.poll_id, 3) + ", reply on " + hex(technaid::reply_id(c), 3);
  if (bus.send(technaid::poll_frame(c)) != can::SendStatus::Ok) {
    s.add("IMU", what, "the poll could not be sent", "a reply", V::NotReadable);
    return;
  }
  can::Frame f;
  while (!reply.complete() && bus.receive(f, deadline) == can::ReceiveStatus::Frame)
    if (!reply.on_frame(f)) s.seen(f);
  if (!reply.complete()) {
    s.add("IMU", what, "no complete reply within " + ms(c.reply_timeout_ms), "a reply",
          V::NotReadable);
    return;
  }
  const technaid::ImuSample& q = reply.sample();
  s.add("IMU", what,
        "quaternion (" + Scan::fmt(q.quaternion[3], 3) + ", " + Scan::fmt(q.quaternion[0], 3) +
            ", " + Scan::fmt(q.quaternion[1], 3) + ", " + Scan::fmt(q.quaternion[2], 3) + ")",
        "a reply", V::Matches);
}

}  // namespace

ProbeReport probe_x2(const X2Config& hw, can::Bus& main, can::Bus* imu, const ProbeOptions& o) {
  hw.validate();
  const auto t0 = can::Clock::now();
  ProbeReport r;
  r.exo = hw.name;
  r.interface = hw.can_interface;
  Scan s(hw, main, o, r);
  interface_lines(s, std::string(main.name()), main, o.main_controller, o.bitrate);
  if (imu) interface_lines(s, std::string(imu->name()), *imu, o.imu_controller, o.bitrate);
  s.listen(o.listen);
  for (int j = 0; j < kJoints; ++j) s.drive(j);
  for (int j = 0; j < kJoints; ++j)
    s.sensor(hw.strain_nodes[j], sensor_tpdo(hw.strain_nodes[j], hw.strain_pdo),
             hw.strain_pdo.configure);
  for (int f = 0; f < kFeet; ++f)
    s.sensor(hw.foot_nodes[f], sensor_tpdo(hw.foot_nodes[f], hw.foot_pdo), hw.foot_pdo.configure);
  if (hw.handle.present) s.sensor(hw.handle.node, handle_tpdo(hw.handle), hw.handle.configure);
  if (hw.imu.present) imu_lines(s, hw.imu, imu ? *imu : main);
  std::size_t nodes = kJoints * 2 + kFeet + (hw.handle.present ? 1 : 0);
  r.reached = r.silent_nodes.size() < nodes;
  r.seconds = std::chrono::duration<double>(can::Clock::now() - t0).count();
  return r;
}

}  // namespace exodyad::devices
