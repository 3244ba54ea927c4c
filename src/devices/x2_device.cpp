// X2Device: construction and the tick path (start-up is in x2_startup.cpp).
#include "devices/x2_device.hpp"

#include <cmath>
#include <stdexcept>

#include "devices/units.hpp"
#include "devices/x2_layout.hpp"

namespace exodyad::devices {

using canopen::Cia402Goal;
using canopen::Cia402State;
using canopen::EventKind;

namespace {

constexpr X2EventKind map_kind(EventKind k) {
  switch (k) {
    case EventKind::BootUp:
      return X2EventKind::NodeBooted;
    case EventKind::HeartbeatLost:
      return X2EventKind::HeartbeatLost;
    case EventKind::HeartbeatResumed:
      return X2EventKind::HeartbeatResumed;
    case EventKind::NmtStateChanged:
      return X2EventKind::NmtStateChanged;
    case EventKind::Emergency:
      return X2EventKind::Emergency;
    case EventKind::EmergencyReset:
      return X2EventKind::EmergencyReset;
    case EventKind::DriveStateChanged:
      return X2EventKind::DriveStateChanged;
    case EventKind::DriveFault:
      return X2EventKind::DriveFault;
    case EventKind::DriveUnknownStatusword:
      return X2EventKind::DriveUnknownStatusword;
    case EventKind::DriveTransitionTimeout:
      return X2EventKind::DriveTransitionTimeout;
    case EventKind::DriveTargetReached:
      return X2EventKind::DriveTargetReached;
    case EventKind::DriveUnexpectedState:
      return X2EventKind::DriveUnexpectedState;
    case EventKind::PdoLengthError:
      return X2EventKind::PdoLengthError;
  }
  return X2EventKind::NodeBooted;
}

}  // namespace

X2Device::X2Device(const X2Config& config, can::Bus& main_bus, can::Bus* imu_bus)
    : config_(config), main_bus_(main_bus), imu_bus_(nullptr), imu_(config.imu) {
  config_.validate();
  if (config_.imu.present && config_.imu.separate_channel) {
    if (!imu_bus)
      throw std::invalid_argument("X2 '" + config_.name +
                                  "': imu.separate_channel is set but no IMU bus was given");
    imu_bus_ = imu_bus;
  }
  canopen::MasterConfig mc;
  mc.node_id = config_.master_node;
  mc.heartbeat_period = std::chrono::milliseconds(config_.heartbeat.master_period_ms);
  mc.sdo_timeout = std::chrono::milliseconds(config_.startup.sdo_timeout_ms);
  master_ = std::make_unique<canopen::Master>(main_bus_, mc);

  const canopen::Cia402Timeouts timeouts(
      std::chrono::milliseconds(config_.startup.transition_timeout_ms));
  for (int j = 0; j < kJoints; ++j) {
    const NodeId n = config_.drive_nodes[j];
    drives_[j] = std::make_unique<canopen::Cia402Drive>(n, master_->events(), timeouts);
    DrivePdos& d = drive_pdos_[j];
    const std::vector<DrivePdo> layout = drive_layout(config_.drive_setup.pdo_layout, n);
    for (const DrivePdo& p : layout) {
      if (!p.valid) continue;
      if (p.direction == canopen::PdoDirection::Transmit)
        d.in.at(d.inputs++) = &master_->add_receive_pdo(p.config.cob_id, p.config.mapping);
      else
        d.out.at(d.outputs++) = &master_->add_transmit_pdo(p.config.cob_id, p.config.mapping);
    }
    namespace cia402 = canopen::cia402;
    constexpr auto in = canopen::PdoDirection::Transmit, out = canopen::PdoDirection::Receive;
    d.statusword = find_mapped(layout, in, cia402::kStatusword);
    d.torque = find_mapped(layout, in, cia402::kTorqueActual);
    d.position = find_mapped(layout, in, cia402::kPositionActual);
    d.velocity = find_mapped(layout, in, cia402::kVelocityActual);
    d.controlword = find_mapped(layout, out, cia402::kControlword);
    d.target = find_mapped(layout, out, cia402::kTargetTorque);
    nodes_.push_back({n, NodeRole::Drive, j, true});
  }
  for (int j = 0; j < kJoints; ++j) {
    const NodeId n = config_.strain_nodes[j];
    const canopen::PdoConfig p = sensor_tpdo(n, config_.strain_pdo);
    strain_pdo_[j] = &master_->add_receive_pdo(p.cob_id, p.mapping);
    nodes_.push_back({n, NodeRole::StrainGauge, j, config_.strain_pdo.configure});
  }
  for (int f = 0; f < kFeet; ++f) {
    const NodeId n = config_.foot_nodes[f];
    const canopen::PdoConfig p = sensor_tpdo(n, config_.foot_pdo);
    foot_pdo_[f] = &master_->add_receive_pdo(p.cob_id, p.mapping);
    nodes_.push_back({n, NodeRole::Foot, f, config_.foot_pdo.configure});
  }
  if (config_.handle.present) {
    const canopen::PdoConfig p = handle_tpdo(config_.handle);
    handle_pdo_ = &master_->add_receive_pdo(p.cob_id, p.mapping);
    nodes_.push_back({config_.handle.node, NodeRole::Handle, -1, config_.handle.configure});
  }

  std::uint32_t expected = (1u << kSlotHandle) - 1;  // drives, strain gauges, feet
  if (config_.handle.present) expected |= 1u << kSlotHandle;
  if (config_.imu.present) expected |= 1u << kSlotImu;
  reading_.expected_mask = expected;
  for (int j = 0; j < kJoints; ++j) strain_offset_[j] = config_.strain[j].offset_raw;
  if (config_.handle.present && config_.handle.dead_man_button >= 0)
    reading_.dead_man_held = false;  // until the handle says otherwise
}

X2Device::~X2Device() = default;

std::string X2Device::prefix() const { return "X2 '" + config_.name + "': "; }

// ---------------------------------------------------------------- tick path

void X2Device::route(const can::Frame& f, Time now) {
  if (config_.imu.present && !imu_bus_ && imu_.on_frame(f)) return;
  master_->dispatch(f, now);
}

void X2Device::drain_main(Time now) {
  can::Frame f;
  while (main_bus_.try_receive(f) == can::ReceiveStatus::Frame) route(f, now);
  if (imu_bus_)
    while (imu_bus_->try_receive(f) == can::ReceiveStatus::Frame) imu_.on_frame(f);
}

void X2Device::sync(Time now) {
  drain_main(now);  // late frames count for the cycle that asked for them
  imu_.begin_cycle();
  reading_.send_failures = 0;
  if (master_->send_sync(now) != can::SendStatus::Ok) ++reading_.send_failures;
  if (config_.imu.present) {
    can::Bus& b = imu_bus_ ? *imu_bus_ : main_bus_;
    if (b.send(technaid::poll_frame(config_.imu)) != can::SendStatus::Ok) ++reading_.send_failures;
  }
  ++cycle_;
}

bool X2Device::pdos_arrived(const DrivePdos& d, const MappedAt& a, const MappedAt& b) const {
  return master_->received_this_cycle(*d.in[a.pdo]) && master_->received_this_cycle(*d.in[b.pdo]);
}

bool X2Device::main_arrived() const {
  const canopen::Master& m = *master_;
  for (int j = 0; j < kJoints; ++j) {
    const DrivePdos& d = drive_pdos_[j];
    for (int k = 0; k < d.inputs; ++k)
      if (!m.received_this_cycle(*d.in[k])) return false;
    if (!m.received_this_cycle(*strain_pdo_[j])) return false;
  }
  for (int f = 0; f < kFeet; ++f)
    if (!m.received_this_cycle(*foot_pdo_[f])) return false;
  return !handle_pdo_ || m.received_this_cycle(*handle_pdo_);
}

bool X2Device::imu_arrived() const { return !config_.imu.present || imu_.complete(); }

const X2Reading& X2Device::read(can::Clock::time_point deadline, Time now) {
  drain_main(now);
  can::Frame f;
  while (!(main_arrived() && imu_arrived())) {
    // Wait on the channel that still owes something; the other one's frames queue meanwhile.
    if (imu_bus_ && main_arrived()) {
      if (imu_bus_->receive(f, deadline) != can::ReceiveStatus::Frame) break;
      imu_.on_frame(f);
    } else {
      if (main_bus_.receive(f, deadline) != can::ReceiveStatus::Frame) break;
      route(f, now);
    }
  }
  decode(now);
  update_missing(now);
  if (started_) {
    // start(): Switched On is requested once each drive has reported a state. A drive found in
    // Fault gets one fault reset first: the usual one is the last session's own (its heartbeat
    // stopped when the previous command exited, and the drive reacted as its 0x6007 says, e.g.
    // after `exodyad calibrate`). A reset moves nothing; a fault whose cause persists comes back
    // and start-up reports the drive in fault after its reset.
    for (int j = 0; j < kJoints; ++j) {
      canopen::Cia402Drive& d = *drives_[j];
      const auto bit = static_cast<std::uint8_t>(1u << j);
      if (!(switch_on_requested_ & bit) && d.has_statusword() &&
          d.state() != Cia402State::Unknown) {
        if (d.faulted()) {  // (a fault reaction ends in Fault, where a reset is taken)
          if (d.state() == Cia402State::Fault && !(fault_reset_sent_ & bit)) {
            d.request(Cia402Goal::FaultReset, now);
            fault_reset_sent_ |= bit;
          }
          continue;
        }
        d.request(Cia402Goal::SwitchedOn, now);
        switch_on_requested_ |= static_cast<std::uint8_t>(1u << j);
      }
    }
  }
  zeroing_step();
  drain_master_events();
  check_bus_state(now);
  return reading_;
}

void X2Device::decode(Time now) {
  const canopen::Master& m = *master_;
  X2Reading& r = reading_;
  r.cycle = cycle_;
  r.time = now;
  std::uint32_t arrived = 0;
  for (int j = 0; j < kJoints; ++j) {
    const DriveMapping& map = config_.drives[j];
    const DrivePdos& d = drive_pdos_[j];
    if (pdos_arrived(d, d.statusword, d.torque)) {
      arrived |= 1u << (kSlotDriveStatus + j);
      const std::uint16_t sw = d.in[d.statusword.pdo]->get<std::uint16_t>(d.statusword.entry);
      drives_[j]->on_statusword(sw, now);
      r.tau_motor[j] =
          torque_units_to_nm(d.in[d.torque.pdo]->get<std::int16_t>(d.torque.entry), map);
    }
    if (pdos_arrived(d, d.position, d.velocity)) {
      arrived |= 1u << (kSlotDrivePosition + j);
      const auto counts = d.in[d.position.pdo]->get<std::int32_t>(d.position.entry);
      r.position_counts[j] = counts;
      r.q[j] = counts_to_rad(counts, map);
      r.qd[j] =
          velocity_units_to_rad_s(d.in[d.velocity.pdo]->get<std::int32_t>(d.velocity.entry), map);
    }
    if (m.received_this_cycle(*strain_pdo_[j])) {
      arrived |= 1u << (kSlotStrain + j);
      r.strain_raw[j] = strain_pdo_[j]->get<std::int32_t>(0);
      r.tau_strain[j] =
          strain_raw_to_nm(r.strain_raw[j], strain_offset_[j], config_.strain[j].scale);
    }
  }
  bool all_enabled = true, any_fault = false;
  for (int j = 0; j < kJoints; ++j) {
    r.statusword[j] = drives_[j]->statusword();
    r.drive_state[j] = drives_[j]->state();
    all_enabled = all_enabled && drives_[j]->operation_enabled();
    any_fault = any_fault || drives_[j]->faulted();
  }
  r.all_operation_enabled = all_enabled;
  r.any_drive_fault = any_fault;
  for (int f = 0; f < kFeet; ++f) {
    if (!m.received_this_cycle(*foot_pdo_[f])) continue;
    arrived |= 1u << (kSlotFoot + f);
    const auto raw = foot_pdo_[f]->get<std::int32_t>(0);
    r.foot_force[f] = foot_raw_to_force(raw, config_);
    r.foot_contact[f] = raw - config_.foot_offset_raw > config_.foot_contact_threshold;
  }
  if (handle_pdo_ && m.received_this_cycle(*handle_pdo_)) {
    arrived |= 1u << kSlotHandle;
    for (int b = 0; b < kButtons; ++b) r.buttons[b] = handle_pdo_->get<std::uint8_t>(b) != 0;
    const HandleConfig& h = config_.handle;
    r.dead_man_held = h.dead_man_button < 0 || r.buttons[h.dead_man_button];
    r.estop_pressed = h.estop_button >= 0 && r.buttons[h.estop_button];
  }
  if (config_.imu.present && imu_.complete()) {
    arrived |= 1u << kSlotImu;
    const technaid::ImuSample& s = imu_.sample();
    r.imu_quaternion_wxyz = {s.quaternion[3], s.quaternion[0], s.quaternion[1], s.quaternion[2]};
    r.imu_gyro = {s.gyro[0], s.gyro[1], s.gyro[2]};
  }
  r.missing_mask = r.expected_mask & ~arrived;
}

void X2Device::update_missing(Time now) {
  X2Reading& r = reading_;
  std::uint32_t worst = 0;
  bool fault = false;
  for (int s = 0; s < kPdoSlots; ++s) {
    if (!(r.expected_mask >> s & 1u)) continue;
    std::uint32_t& n = r.consecutive_missing[s];
    const std::uint32_t bit = 1u << s;
    if (r.missing_mask & bit) {
      ++n;
      ++r.missing_total;
      if (n == config_.max_missing_cycles + 1) {
        fault_slots_ |= bit;
        push(X2EventKind::PdoMissingFault, now, 0, static_cast<std::uint32_t>(s));
      }
    } else {
      n = 0;
      if (fault_slots_ & bit) {
        fault_slots_ &= ~bit;
        push(X2EventKind::PdoRecovered, now, 0, static_cast<std::uint32_t>(s));
      }
    }
    worst = n > worst ? n : worst;
    fault = fault || n > config_.max_missing_cycles;
  }
  r.max_consecutive_missing = worst;
  r.missing_fault = fault;
}

void X2Device::write(Time now) {
  for (int j = 0; j < kJoints; ++j) {
    canopen::Cia402Drive& d = *drives_[j];
    const std::uint16_t cw = d.controlword(now);
    const double cmd = torque_cmd_[j];
    const std::int16_t units = d.operation_enabled() && std::isfinite(cmd)
                                   ? nm_to_torque_units(cmd, config_.drives[j])
                                   : 0;
    DrivePdos& o = drive_pdos_[j];
    o.out[o.controlword.pdo]->set<std::uint16_t>(o.controlword.entry, cw);
    o.out[o.target.pdo]->set<std::int16_t>(o.target.entry, units);
    for (int k = 0; k < o.outputs; ++k)
      if (master_->send(*o.out[k]) != can::SendStatus::Ok) ++reading_.send_failures;
  }
  master_->poll(now);
  drain_master_events();
  check_bus_state(now);
}

canopen::Cia402Request X2Device::request(int joint, Cia402Goal goal, Time now) {
  if (joint < 0 || joint >= kJoints)
    throw std::invalid_argument(prefix() + "request: joint must be 0..3");
  return drives_[joint]->request(goal, now);
}

X2Device::Requests X2Device::request(Cia402Goal goal, Time now) {
  Requests r{};
  for (int j = 0; j < kJoints; ++j) r[j] = drives_[j]->request(goal, now);
  return r;
}

// ---------------------------------------------------------------- zeroing

void X2Device::start_strain_zeroing(std::uint32_t cycles) {
  if (cycles == 0) throw std::invalid_argument(prefix() + "strain zeroing needs at least 1 cycle");
  zeroing_ = ZeroingState::Running;
  zeroing_cycles_ = cycles;
  zeroing_count_.fill(0);
  zeroing_sum_.fill(0);
  zeroing_constant_ = zeroing_varied_ = 0;
}

void X2Device::zeroing_step() {
  if (zeroing_ != ZeroingState::Running) return;
  bool done = true;
  for (int j = 0; j < kJoints; ++j) {
    if (zeroing_count_[j] < zeroing_cycles_ && reading_.fresh(kSlotStrain + j)) {
      const std::int32_t raw = reading_.strain_raw[j];
      if (zeroing_count_[j] == 0) zeroing_first_[j] = raw;
      if (raw != zeroing_first_[j]) zeroing_varied_ |= static_cast<std::uint8_t>(1u << j);
      zeroing_sum_[j] += raw;
      ++zeroing_count_[j];
    }
    done = done && zeroing_count_[j] >= zeroing_cycles_;
  }
  if (!done) return;
  for (int j = 0; j < kJoints; ++j) strain_offset_[j] = zeroing_sum_[j] / zeroing_count_[j];
  zeroing_constant_ = static_cast<std::uint8_t>(~zeroing_varied_ & 0x0F);
  zeroing_ = ZeroingState::Done;
}

// ---------------------------------------------------------------- events

void X2Device::push(X2EventKind kind, Time now, NodeId node, std::uint32_t value) {
  X2Event e;
  e.time = now;
  e.kind = kind;
  e.node = node;
  e.value = value;
  if (node != 0) {
    const NodeInfo i = node_info(config_, node);
    e.role = i.role;
    e.index = i.index;
  } else if (kind == X2EventKind::PdoMissingFault || kind == X2EventKind::PdoRecovered) {
    const int s = static_cast<int>(value);
    if (s < kSlotStrain) {
      e.role = NodeRole::Drive;
      e.index = s % kJoints;
      e.node = config_.drive_nodes[e.index];
    } else if (s < kSlotFoot) {
      e.role = NodeRole::StrainGauge;
      e.index = s - kSlotStrain;
      e.node = config_.strain_nodes[e.index];
    } else if (s < kSlotHandle) {
      e.role = NodeRole::Foot;
      e.index = s - kSlotFoot;
      e.node = config_.foot_nodes[e.index];
    } else if (s == kSlotHandle) {
      e.role = NodeRole::Handle;
      e.node = config_.handle.node;
    } else {
      e.role = NodeRole::Imu;
    }
  }
  events_.push(e);
}

void X2Device::drain_master_events() {
  canopen::Event ce;
  while (master_->events().pop(ce)) {
    // Boot-ups before start() are the start-up's own (reset communication).
    if (ce.kind == EventKind::BootUp && !started_) continue;
    X2Event e;
    e.time = ce.time;
    e.kind = map_kind(ce.kind);
    e.node = ce.node;
    e.code = ce.code;
    e.error_register = ce.error_register;
    e.vendor = ce.vendor;
    e.value = ce.value;
    if (ce.kind == EventKind::PdoLengthError) {
      // value = COB-ID; the node is in its low 7 bits (predefined connection set).
      e.node = static_cast<NodeId>(ce.value & 0x7F);
    }
    const NodeInfo i = node_info(config_, e.node);
    e.role = i.role;
    e.index = i.index;
    // A drive start() found in Fault, before it asked for Switched On: that fault is the
    // start-up's to reset (it fails the start-up if it persists), not one of this session.
    if (e.kind == X2EventKind::DriveFault && i.role == NodeRole::Drive && started_ &&
        !(switch_on_requested_ & (1u << i.index)))
      continue;
    events_.push(e);
  }
}

void X2Device::check_bus_state(Time now) {
  const auto check = [&](can::Bus& bus, can::BusState& last, std::uint8_t channel) {
    const can::BusState s = bus.state();
    if (s == last) return;
    last = s;
    X2Event e;
    e.time = now;
    e.kind = X2EventKind::BusStateChanged;
    e.channel = channel;
    e.bus_state = s;
    e.value = static_cast<std::uint32_t>(s);
    events_.push(e);
  };
  check(main_bus_, reading_.bus_state, 0);
  if (imu_bus_) check(*imu_bus_, reading_.imu_bus_state, 1);
  if (imu_.malformed() != imu_malformed_seen_) {
    imu_malformed_seen_ = imu_.malformed();
    X2Event e;
    e.time = now;
    e.kind = X2EventKind::ImuMalformed;
    e.role = NodeRole::Imu;
    events_.push(e);
  }
}

}  // namespace exodyad::devices
