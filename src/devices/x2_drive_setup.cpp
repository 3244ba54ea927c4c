// X2Device start-up, the drives: what probe checks is checked first, read only, on every drive
// (modes, rated torque, a kept mapping, a kept 0x6007), so that a drive that cannot run the
// description refuses before anything is written; then the drive set-up of the description is
// written, and every value is read back. A difference stops the start-up with the exo, the node,
// its joint, the object, the value written and the value read.
#include <cmath>
#include <cstdio>

#include "canopen/cia402.hpp"
#include "canopen/drive_setup.hpp"
#include "canopen/heartbeat.hpp"
#include "devices/units.hpp"
#include "devices/x2_device.hpp"
#include "devices/x2_drive_objects.hpp"
#include "model/names.hpp"

namespace exodyad::devices {

namespace cia402 = canopen::cia402;
using canopen::SdoResult;

namespace {

template <class T>
std::string shown(T v) {
  if constexpr (sizeof(T) == 4 && std::is_unsigned_v<T>) return hex(v, 8);
  return std::to_string(+v);
}

// One drive's SDO exchange, with messages that say which exo, node and joint.
class DriveSdo {
 public:
  DriveSdo(canopen::SdoClient& sdo, const X2Config& c, int joint)
      : sdo_(sdo),
        node_(c.drive_nodes[joint]),
        where_("X2 '" + c.name + "': " + describe_node(c, node_) + ": ") {}
  const std::string& where() const { return where_; }
  NodeId node() const { return node_; }
  canopen::SdoClient& sdo() { return sdo_; }

  // "" or why it failed.
  template <class T>
  std::string read(std::uint16_t index, std::uint8_t sub, const char* name, T& out) {
    const SdoResult r = sdo_.read(node_, index, sub, out);
    if (r.ok()) return {};
    return where_ + "reading " + object_label(index, sub, name) + ": " + r.message();
  }
  template <class T>
  std::string write(std::uint16_t index, std::uint8_t sub, const char* name, T value) {
    SdoResult r = sdo_.write(node_, index, sub, value);
    if (!r.ok())
      return where_ + "writing " + shown(value) + " to " + object_label(index, sub, name) + ": " +
             r.message();
    T back{};
    if (std::string e = read(index, sub, name, back); !e.empty()) return e;
    if (back == value) return {};
    return where_ + object_label(index, sub, name) + ": wrote " + shown(value) + ", read back " +
           shown(back);
  }

 private:
  canopen::SdoClient& sdo_;
  NodeId node_;
  std::string where_;
};

StartupResult failed(std::string message, NodeId node) {
  StartupResult r;
  r.ok = false;
  r.message = std::move(message);
  r.failed_nodes = {node};
  return r;
}

// The read-only checks of one drive (the same as probe's verdicts that stop a run).
std::string check_drive(DriveSdo& d, const X2Config& c, int joint) {
  const DriveSetup& s = c.drive_setup;
  std::uint32_t modes = 0;
  if (std::string e = d.read(cia402::kSupportedModes, 0, "supported drive modes", modes);
      !e.empty())
    return e;
  const canopen::ModeOfOperation mode = mode_of_operation(s.drive_mode);
  if (!(modes & canopen::supported_mode_bit(mode)))
    return d.where() + "0x6502 supported drive modes " + hex(modes, 8) + " has no " +
           canopen::to_string(mode) + " (" + std::to_string(static_cast<int>(mode)) +
           "): drive_setup.drive_mode = \"" + to_string(s.drive_mode) +
           "\" cannot be set; the drive supports " + canopen::supported_modes_text(modes);

  std::uint32_t rated = 0;
  if (std::string e = d.read(cia402::kMotorRatedTorque, 0, "motor rated torque", rated); !e.empty())
    return e;
  const auto want =
      static_cast<std::uint32_t>(std::lround(c.drives[joint].motor_rated_torque * 1000));
  if (rated != want) {
    return d.where() + "0x6076 motor rated torque reads " + std::to_string(rated) +
           " mNm, the description's drives." + model::joint_key(joint) + ".motor_rated_torque is " +
           std::to_string(want) +
           " mNm: every torque would be scaled by the wrong unit (set motor_rated_torque to what "
           "the drive says, or check the drive)";
  }

  if (s.pdo_layout == PdoLayout::Factory)
    for (const DrivePdo& p : drive_layout(PdoLayout::Factory, d.node())) {
      const PdoParameters read = read_pdo(d.sdo(), d.node(), p.direction, p.number);
      if (const std::string diff = pdo_difference(read, p); !diff.empty())
        return d.where() + pdo_name(p.direction, p.number) + " (" + hex(read.comm_index(), 4) +
               "/" + hex(read.map_index(), 4) + ") " + diff +
               ": pdo_layout = \"factory\" keeps the drive's mapping, which is not the X2's "
               "factory one; set pdo_layout = \"compact\" to remap it";
    }

  if (s.abort_connection_option < 0) {
    std::int16_t option = 0;
    if (std::string e =
            d.read(cia402::kAbortConnectionOption, 0, "abort connection option code", option);
        !e.empty())
      return e;
    if (option == 0)
      return d.where() +
             "0x6007 abort connection option code is 0 (no action): the drive would keep "
             "applying its last torque after the engine died; set "
             "drive_setup.abort_connection_option to 1 (fault), 2 or 3";
  }
  return {};
}

std::string write_pdos(DriveSdo& d) {
  for (const DrivePdo& p : drive_layout(PdoLayout::Compact, d.node())) {
    const SdoResult r =
        p.valid ? canopen::configure_pdo(d.sdo(), d.node(), p.direction, p.number, p.config)
                : canopen::disable_pdo(d.sdo(), d.node(), p.direction, p.number);
    if (!r.ok())
      return d.where() + "configuring " + pdo_name(p.direction, p.number) + ": " + r.message();
    const PdoParameters read = read_pdo(d.sdo(), d.node(), p.direction, p.number);
    if (const std::string diff = pdo_difference(read, p); !diff.empty())
      return d.where() + pdo_name(p.direction, p.number) + " written as " + describe(p, d.node()) +
             ", read back " + diff;
  }
  return {};
}

std::string write_setup(DriveSdo& d, const X2Config& c, int joint, canopen::Duration period) {
  const DriveSetup& s = c.drive_setup;
  std::string e;
  if (s.pdo_layout == PdoLayout::Compact && !(e = write_pdos(d)).empty()) return e;
  if (!(e = d.write<std::uint16_t>(0x1017, 0, "producer heartbeat time",
                                   c.heartbeat.node_period_ms))
           .empty())
    return e;
  if (c.heartbeat.drive_consumer_ms != 0 &&
      !(e = d.write<std::uint32_t>(
            0x1016, 1, "consumer heartbeat time",
            canopen::heartbeat_consumer_entry(c.master_node, c.heartbeat.drive_consumer_ms)))
           .empty())
    return e;
  if (s.abort_connection_option >= 0 &&
      !(e = d.write<std::int16_t>(cia402::kAbortConnectionOption, 0, "abort connection option code",
                                  static_cast<std::int16_t>(s.abort_connection_option)))
           .empty())
    return e;
  if (s.error_behaviour >= 0 &&
      !(e = d.write<std::uint8_t>(0x1029, 1, "error behaviour (communication error)",
                                  static_cast<std::uint8_t>(s.error_behaviour)))
           .empty())
    return e;
  if (c.quick_stop_option >= 0 &&
      !(e = d.write<std::int16_t>(cia402::kQuickStopOption, 0, "quick stop option code",
                                  static_cast<std::int16_t>(c.quick_stop_option)))
           .empty())
    return e;
  if (c.drive_torque_limit > 0 &&
      !(e = d.write<std::uint16_t>(cia402::kMaxTorque, 0, "max torque",
                                   nm_to_torque_limit(c.drive_torque_limit, c.drives[joint])))
           .empty())
    return e;
  if (s.drive_mode == DriveMode::CyclicSyncTorque) {
    // The cycle the drive interpolates over is the SYNC period: 0x60C2 as value x 10^index s
    // in the finest unit that holds it in 1..255 (333 Hz: 30 x 100 us; the period's remaining
    // 3 us are below the drive's resolution), and 0x1006 in us, which also lets the drive
    // supervise SYNC.
    const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(period).count();
    std::int8_t index = 0;
    std::int64_t value = 0;
    for (int i = -6, unit = 1'000; i <= -3 && index == 0; ++i, unit *= 10) {
      const std::int64_t v = (ns + unit / 2) / unit;
      if (v >= 1 && v <= 255) {
        index = static_cast<std::int8_t>(i);
        value = v;
      }
    }
    if (index == 0)
      return d.where() + "0x60C2 interpolation time period: a control period of " +
             std::to_string(ns) + " ns does not fit 1..255 ms";
    if (!(e = d.write<std::int8_t>(cia402::kInterpolationPeriod, 2, "interpolation time index",
                                   index))
             .empty() ||
        !(e = d.write<std::uint8_t>(cia402::kInterpolationPeriod, 1,
                                    "interpolation time period value",
                                    static_cast<std::uint8_t>(value)))
             .empty() ||
        !(e = d.write<std::uint32_t>(0x1006, 0, "communication cycle period",
                                     static_cast<std::uint32_t>((ns + 500) / 1000)))
             .empty())
      return e;
  }
  const canopen::ModeOfOperation mode = mode_of_operation(s.drive_mode);
  const SdoResult r =
      canopen::set_mode_of_operation(d.sdo(), d.node(), mode, std::chrono::milliseconds(200));
  if (r.ok()) return {};
  if (r.status == SdoResult::Status::VerifyFailed) {
    std::int8_t display = 0;
    d.sdo().read(d.node(), cia402::kModesDisplay, 0, display);
    return d.where() + "0x6060 modes of operation: wrote " +
           std::to_string(static_cast<int>(mode)) + ", 0x6061 shows " + std::to_string(display) +
           " after 200 ms";
  }
  return d.where() + "writing " + std::to_string(static_cast<int>(mode)) +
         " to 0x6060:00 modes of operation: " + r.message();
}

}  // namespace

StartupResult X2Device::configure_drives(canopen::Duration period) {
  canopen::SdoClient& sdo = master_->sdo();
  for (int j = 0; j < kJoints; ++j) {
    DriveSdo d(sdo, config_, j);
    if (std::string e = check_drive(d, config_, j); !e.empty()) return failed(e, d.node());
  }
  for (int j = 0; j < kJoints; ++j) {
    DriveSdo d(sdo, config_, j);
    if (std::string e = write_setup(d, config_, j, period); !e.empty()) return failed(e, d.node());
  }
  return {};
}

}  // namespace exodyad::devices
