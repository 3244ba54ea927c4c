// X2Device start-up: boot-up detection, SDO configuration, NMT start, Switched On. Blocking and
// wall-clock bound; never called inside a tick.
#include <chrono>
#include <cstdio>
#include <thread>

#include "canopen/pdo_config.hpp"
#include "devices/units.hpp"
#include "devices/x2_device.hpp"
#include "devices/x2_drive_objects.hpp"
#include "devices/x2_layout.hpp"

namespace exodyad::devices {

using canopen::Cia402State;
using canopen::SdoResult;
using std::chrono::milliseconds;

namespace {

StartupResult failure(std::string message, std::vector<NodeId> nodes = {}) {
  StartupResult r;
  r.ok = false;
  r.message = std::move(message);
  r.failed_nodes = std::move(nodes);
  return r;
}

}  // namespace

StartupResult X2Device::boot_all() {
  canopen::Master& m = *master_;
  drain_main(Time{});  // boot-ups from power-on do not answer the reset below
  std::vector<std::uint32_t> before;
  for (const NodeEntry& n : nodes_) before.push_back(m.boot_count(n.node));
  // Broadcast: this exo's bus carries only its own nodes (one X2 per channel).
  if (m.nmt().reset_communication(0) != can::SendStatus::Ok)
    return failure(prefix() + "cannot send NMT reset communication on " +
                   std::string(main_bus_.name()) + " (bus state " +
                   can::to_string(main_bus_.state()) + ")");
  const auto deadline = can::Clock::now() + milliseconds(config_.startup.boot_timeout_ms);
  std::vector<NodeId> missing;
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    const auto left = std::max(deadline - can::Clock::now(), can::Clock::duration::zero());
    if (!m.wait_for_boot_up(nodes_[i].node, left, before[i])) missing.push_back(nodes_[i].node);
  }
  if (missing.empty()) return {};
  std::string msg = prefix() + "no boot-up within " +
                    std::to_string(config_.startup.boot_timeout_ms) +
                    " ms after NMT reset communication from ";
  for (std::size_t i = 0; i < missing.size(); ++i)
    msg += (i ? ", " : "") + describe_node(config_, missing[i]);
  return failure(msg + " on " + std::string(main_bus_.name()), missing);
}

StartupResult X2Device::read_serials() {
  serials_.clear();
  for (const NodeEntry& n : nodes_) {
    std::uint32_t v = 0;
    NodeSerial s{n.node, std::nullopt};
    if (master_->sdo().read(n.node, 0x1018, 4, v).ok()) s.serial = v;
    serials_.push_back(s);
  }
  if (config_.calibrated_serials.empty()) return {};
  const auto text = [](const std::optional<std::uint32_t>& v) {
    return v ? hex(*v, 8) : std::string("none (0x1018:04 not readable)");
  };
  for (const NodeSerial& now : serials_) {
    const NodeSerial* then = nullptr;
    for (const NodeSerial& c : config_.calibrated_serials)
      if (c.node == now.node) then = &c;
    if (then != nullptr && then->serial == now.serial) continue;
    return failure(prefix() + describe_node(config_, now.node) + " has serial " + text(now.serial) +
                       ", " + config_.calibration_name +
                       (then ? " was made with " + text(then->serial) : " names no such node") +
                       ": a calibration of other devices; redo exodyad calibrate (all)",
                   {now.node});
  }
  return {};
}

StartupResult X2Device::calibrate_strain_nodes() {
  if (!strain_node_settle_ || !config_.strain_internal_calibration) return {};
  canopen::SdoClient& sdo = master_->sdo();
  for (int j = 0; j < kJoints; ++j) {
    std::uint8_t ignored[4];
    const SdoResult r = sdo.upload(config_.strain_nodes[j], 0x7050, 0xFF, ignored);
    if (!r.ok())
      return failure(prefix() + "internal calibration of " +
                         describe_node(config_, config_.strain_nodes[j]) + " (SDO upload of " +
                         "0x7050:FF): " + r.message() +
                         "; set strain_internal_calibration = false if the nodes lack it",
                     {config_.strain_nodes[j]});
  }
  std::this_thread::sleep_for(*strain_node_settle_);
  return {};
}

StartupResult X2Device::sdo_failure(NodeId node, const SdoResult& r) const {
  return failure(prefix() + "configuring " + describe_node(config_, node) + ": " + r.message(),
                 {node});
}

StartupResult X2Device::configure_sensors() {
  canopen::SdoClient& sdo = master_->sdo();
  for (const NodeEntry& n : nodes_) {
    if (n.role == NodeRole::Drive || !n.configured) continue;
    const canopen::PdoConfig p =
        n.role == NodeRole::Handle
            ? handle_tpdo(config_.handle)
            : sensor_tpdo(n.node, n.role == NodeRole::Foot ? config_.foot_pdo : config_.strain_pdo);
    SdoResult r = canopen::configure_pdo(sdo, n.node, canopen::PdoDirection::Transmit, 1, p);
    if (r.ok()) r = canopen::set_heartbeat_producer(sdo, n.node, config_.heartbeat.node_period_ms);
    if (!r.ok()) return sdo_failure(n.node, r);
  }
  return {};
}

StartupResult X2Device::configure_imu() {
  if (!config_.imu.present) return {};
  can::Bus& bus = imu_bus_ ? *imu_bus_ : main_bus_;
  const ImuConfig& c = config_.imu;
  if (c.set_mode_at_start_up) {
    bus.send(technaid::command_frame(c, technaid::kStopCapture));
    bus.send(technaid::command_frame(c, technaid::kModeQuaternionGyro));
  }
  imu_.begin_cycle();
  const auto deadline = can::Clock::now() + milliseconds(c.reply_timeout_ms);
  if (bus.send(technaid::poll_frame(c)) == can::SendStatus::Ok) {
    can::Frame f;
    while (!imu_.complete() && bus.receive(f, deadline) == can::ReceiveStatus::Frame) {
      if (imu_bus_)
        imu_.on_frame(f);
      else
        route(f, Time{});
    }
  }
  if (imu_.complete()) return {};
  std::string msg = prefix() + "IMU (network id " + std::to_string(c.network_id) + ", replies on " +
                    hex(technaid::reply_id(c), 3) + ") did not answer a poll on " +
                    hex(c.poll_id, 3) + " within " + std::to_string(c.reply_timeout_ms) +
                    " ms on " + std::string(bus.name());
  return failure(msg);
}

StartupResult X2Device::configure(canopen::Duration cycle_period) {
  if (StartupResult r = boot_all(); !r) return r;
  if (StartupResult r = read_serials(); !r) return r;
  if (StartupResult r = configure_drives(cycle_period); !r) return r;
  if (StartupResult r = configure_sensors(); !r) return r;
  if (StartupResult r = configure_imu(); !r) return r;
  return calibrate_strain_nodes();
}

void X2Device::start(Time now) {
  canopen::Master& m = *master_;
  for (const NodeEntry& n : nodes_) m.nmt().start(n.node);
  const auto timeout = milliseconds(config_.heartbeat.master_consumer_ms);
  if (config_.heartbeat.node_period_ms > 0)
    for (const NodeEntry& n : nodes_)
      if (n.configured) m.watch_heartbeat(n.node, timeout, now);
  drain_master_events();  // configuration-time events (boot-ups dropped, EMCYs kept)
  started_ = true;
  started_at_ = now;
  switch_on_requested_ = 0;
  fault_reset_sent_ = 0;
}

bool X2Device::switched_on() const {
  for (const auto& d : drives_)
    if (d->state() != Cia402State::SwitchedOn && d->state() != Cia402State::OperationEnabled)
      return false;
  return true;
}

StartupResult X2Device::switch_on_status(Time now) const {
  if (switched_on()) return {};
  StartupResult r;
  if (now - started_at_ < milliseconds(config_.startup.switch_on_timeout_ms)) {
    r.pending = true;
    return r;
  }
  r.ok = false;
  r.message = prefix() + "not in Switched On " +
              std::to_string(config_.startup.switch_on_timeout_ms) + " ms after NMT start: ";
  bool first = true;
  for (int j = 0; j < kJoints; ++j) {
    const canopen::Cia402Drive& d = *drives_[j];
    if (d.state() == Cia402State::SwitchedOn || d.state() == Cia402State::OperationEnabled)
      continue;
    char sw[8];
    std::snprintf(sw, sizeof sw, "0x%04X", d.statusword());
    r.message += (first ? "" : ", ") + describe_node(config_, d.node()) + " in " +
                 canopen::to_string(d.state()) +
                 (fault_reset_sent_ >> j & 1u ? " after a fault reset" : "") +
                 (d.has_statusword() ? std::string(" (statusword ") + sw + ")"
                                     : std::string(" (no statusword received)"));
    r.failed_nodes.push_back(d.node());
    first = false;
  }
  return r;
}

StartupResult X2Device::start_up(std::span<X2Device* const> devices, StartupClock& clock) {
  for (X2Device* d : devices)
    if (StartupResult r = d->configure(clock.period()); !r) return r;
  const Time t0 = clock.now();
  for (X2Device* d : devices) d->start(t0);
  for (;;) {
    const Time t = clock.next_cycle();
    for (X2Device* d : devices) d->sync(t);
    // Real time: the answers of one cycle arrive within a few hundred microseconds.
    const auto deadline = can::Clock::now() + milliseconds(2);
    for (X2Device* d : devices) d->read(deadline, t);
    for (X2Device* d : devices) d->write(t);
    bool all = true;
    for (X2Device* d : devices) {
      StartupResult r = d->switch_on_status(t);
      if (!r.ok) return r;
      all = all && !r.pending;
    }
    if (all) return {};
  }
}

StartupResult X2Device::start_up(StartupClock& clock) {
  X2Device* self[] = {this};
  return start_up(self, clock);
}

}  // namespace exodyad::devices
