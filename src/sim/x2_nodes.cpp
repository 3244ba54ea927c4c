#include "sim/x2_nodes.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "canopen/cia402.hpp"
#include "canopen/sync.hpp"
#include "devices/units.hpp"
#include "devices/x2_layout.hpp"
#include "model/names.hpp"

namespace exodyad::sim {

namespace dev = devices;
using canopen::Cia402State;
using canopen::SlaveNode;
namespace cia402 = canopen::cia402;

namespace {

constexpr int kStrainBase = dev::kJoints;
constexpr int kFootBase = 2 * dev::kJoints;
constexpr int kHandleIndex = kFootBase + dev::kFeet;

// CiA 301 0x1000 device types: 402 servo drive, 404 measuring device, 401 generic I/O.
constexpr std::uint32_t kDeviceTypeDrive = 0x00020192;
constexpr std::uint32_t kDeviceTypeSensor = 0x00000194;
constexpr std::uint32_t kDeviceTypeIo = 0x00000191;

std::unique_ptr<SlaveNode> make_sensor(NodeId id, std::uint32_t type, std::string name,
                                       std::uint16_t index, bool handle, std::uint8_t count,
                                       canopen::PdoConfig tpdo, const X2Firmware& fw,
                                       std::uint32_t serial_base) {
  auto od = std::make_unique<canopen::ObjectDictionary>();
  od->add<std::uint8_t>(index, 0, canopen::Access::Const, count, "highest sub-index supported");
  for (std::uint8_t s = 1; s <= count; ++s) {
    if (handle)
      od->add<std::uint8_t>(index, s, canopen::Access::RO, 0, "button " + std::to_string(s - 1),
                            true);
    else
      od->add<std::int32_t>(index, s, canopen::Access::RO, 0, "value " + std::to_string(s), true);
  }
  canopen::SlaveConfig c;
  c.node_id = id;
  c.device_type = type;
  c.device_name = std::move(name);
  c.serial = serial_base + id;
  auto node = std::make_unique<SlaveNode>(c, std::move(od));
  // What the node sends without configuration, on its own once operational (CORC receives it
  // as it comes); the master may reconfigure it.
  tpdo.transmission_type = canopen::transmission::kEventProfile;
  tpdo.event_time_ms = fw.sensor_event_timer_ms;
  node->pdos().set_default(canopen::SlavePdos::Direction::Transmit, 1, tpdo);
  return node;
}

canopen::PdoConfig pdo(std::uint32_t cob_id, std::uint8_t type, canopen::PdoMapping mapping) {
  canopen::PdoConfig c;
  c.cob_id = cob_id;
  c.transmission_type = type;
  c.mapping = mapping;
  return c;
}

}  // namespace

void set_factory_drive_pdos(SlaveNode& drive) {
  using D = canopen::SlavePdos::Direction;
  using canopen::PdoMapping;
  const NodeId n = drive.node_id();
  constexpr std::uint8_t kEverySync = 1, kOnArrival = canopen::transmission::kEventProfile;
  canopen::SlavePdos& p = drive.pdos();
  p.set_default(D::Transmit, 1,
                pdo(canopen::cob::tpdo(1, n), kEverySync,
                    PdoMapping{}.add<std::uint16_t>(cia402::kStatusword)));
  p.set_default(D::Transmit, 2,
                pdo(canopen::cob::tpdo(2, n), kEverySync,
                    PdoMapping{}
                        .add<std::int32_t>(cia402::kPositionActual)
                        .add<std::int32_t>(cia402::kVelocityActual)));
  p.set_default(D::Transmit, 3,
                pdo(canopen::cob::tpdo(3, n), kEverySync,
                    PdoMapping{}.add<std::int16_t>(cia402::kTorqueActual)));
  p.set_default(D::Receive, 1,
                pdo(canopen::cob::rpdo(1, n), kOnArrival,
                    PdoMapping{}.add<std::uint16_t>(cia402::kControlword)));
  p.set_default(D::Receive, 4,
                pdo(canopen::cob::rpdo(4, n), kOnArrival,
                    PdoMapping{}.add<std::int16_t>(cia402::kTargetTorque)));
}

void match_sensors_to(const dev::X2Config& hw, SensorConfig& s) {
  const dev::DriveMapping& d = hw.drives[0];
  s.encoder_counts_per_rad = d.counts_per_rad();
  s.velocity_unit = d.velocity_unit;
  s.motor_torque_unit = d.torque_unit();
  for (int j = 0; j < dev::kJoints; ++j) s.strain_resolution[j] = std::abs(hw.strain[j].scale);
}

// ---------------------------------------------------------------- transmit gates

class X2Nodes::Gate final : public canopen::TxGate {
 public:
  Gate(X2Nodes& owner, NodeId node) : owner_(owner), node_(node) {}
  bool pass(const can::Frame&) override { return owner_.pass(node_, false); }

 private:
  X2Nodes& owner_;
  NodeId node_;
};

bool X2Nodes::pass(NodeId from, bool imu) {
  if (imu && imu_silent_.load(std::memory_order_relaxed)) return false;
  const std::uint32_t burst = burst_cycles_.load(std::memory_order_relaxed);
  const NodeId burst_node = burst_node_.load(std::memory_order_relaxed);
  bool lost = burst > 0 && (burst_node == 0 || (!imu && burst_node == from));
  const double p = loss_probability_.load(std::memory_order_relaxed);
  // Draw only when loss is on, so that switching it on does not shift other random streams.
  if (!lost && p > 0) lost = (imu ? imu_rng_ : main_rng_).uniform() < p;
  if (lost) dropped_.fetch_add(1, std::memory_order_relaxed);
  return !lost;
}

// ---------------------------------------------------------------- IMU responder

ImuResponder::ImuResponder(const dev::ImuConfig& config, X2Nodes& owner)
    : config_(config), owner_(owner) {}

void ImuResponder::set_sample(const dev::technaid::ImuSample& s) {
  std::lock_guard lock(mutex_);
  sample_ = s;
}

void ImuResponder::on_frame(const can::Frame& f) { handle(f); }

bool ImuResponder::handle(const can::Frame& f) {
  if (f.extended || f.rtr) return false;
  if (f.id == config_.network_id && f.dlc == 1) {
    if (f.data[0] == dev::technaid::kStopCapture) capturing_ = false;
    if (f.data[0] == dev::technaid::kModeQuaternionGyro) capturing_ = true;
    return true;
  }
  const bool poll = f.dlc == 0 && (f.id == config_.poll_id || f.id == config_.network_id);
  if (!poll) return false;
  if (!capturing_ || !bus_) return true;
  dev::technaid::ImuSample s;
  {
    std::lock_guard lock(mutex_);
    s = sample_;
  }
  std::array<can::Frame, dev::technaid::kReplyFrames> reply;
  dev::technaid::encode_reply(config_, s, reply);
  for (const can::Frame& r : reply)
    if (owner_.pass(0, true)) bus_->send(r);
  ++replies_;
  return true;
}

// ---------------------------------------------------------------- nodes

X2Nodes::X2Nodes(const dev::X2Config& hw, SimulatedExo& exo, const canopen::TimeSource& clock,
                 NodesMode mode, std::uint64_t seed, const X2Firmware& fw)
    : hw_(hw), exo_(exo), clock_(clock), mode_(mode), main_rng_(seed), imu_rng_(seed) {
  hw_.validate();
  imu_rng_ = main_rng_.split();
  for (int j = 0; j < dev::kJoints; ++j) {
    canopen::SlaveConfig c;
    c.node_id = hw_.drive_nodes[j];
    c.device_type = kDeviceTypeDrive;
    c.device_name = std::string("X2 drive, ") + model::joint_text(j) + " (simulated)";
    c.serial = exo.config().serial_base + c.node_id;
    c.cia402 = true;
    c.pdo_changes_in_operational = fw.pdo_changes_in_operational;
    // A drive's fault reaction takes a few milliseconds (two control periods here), so the
    // master sees Fault reaction active before Fault.
    c.cia402_config.fault_reaction_time = std::chrono::milliseconds(6);
    c.cia402_config.supported_modes = fw.supported_modes;
    c.cia402_config.abort_connection_option = fw.abort_connection_option;
    c.cia402_config.abort_connection_writable = fw.abort_connection_writable;
    c.cia402_config.motor_rated_torque_mnm =
        fw.motor_rated_torque_mnm != 0
            ? fw.motor_rated_torque_mnm
            : static_cast<std::uint32_t>(std::lround(hw_.drives[j].motor_rated_torque * 1000));
    nodes_.push_back(std::make_unique<SlaveNode>(c));
    set_factory_drive_pdos(*nodes_.back());
  }
  for (int j = 0; j < dev::kJoints; ++j) {
    const NodeId id = hw_.strain_nodes[j];
    nodes_.push_back(
        make_sensor(id, kDeviceTypeSensor, std::string("X2 strain gauge, ") + model::joint_text(j),
                    hw_.strain_pdo.value_index, false, 2, dev::sensor_tpdo(id, hw_.strain_pdo), fw,
                    exo.config().serial_base));
  }
  for (int f = 0; f < dev::kFeet; ++f) {
    const NodeId id = hw_.foot_nodes[f];
    nodes_.push_back(make_sensor(id, kDeviceTypeSensor,
                                 std::string("X2 foot sensor, ") + dev::foot_name(f),
                                 hw_.foot_pdo.value_index, false, 2,
                                 dev::sensor_tpdo(id, hw_.foot_pdo), fw, exo.config().serial_base));
  }
  if (hw_.handle.present)
    nodes_.push_back(make_sensor(hw_.handle.node, kDeviceTypeIo, "X2 handle",
                                 hw_.handle.value_index, true, dev::kButtons,
                                 dev::handle_tpdo(hw_.handle), fw, exo.config().serial_base));
  for (auto& n : nodes_) {
    gates_.push_back(std::make_unique<Gate>(*this, n->node_id()));
    n->set_tx_gate(gates_.back().get());
    n->set_time_source(&clock_);
  }
  imu_ = std::make_unique<ImuResponder>(hw_.imu, *this);
  write_objects();
}

X2Nodes::~X2Nodes() = default;

void X2Nodes::connect(can::Bus& main, can::Bus* imu) {
  if (hw_.imu.present && hw_.imu.separate_channel && !imu)
    throw std::invalid_argument("X2Nodes '" + hw_.name +
                                "': imu.separate_channel is set but no IMU bus was given");
  for (auto& n : nodes_) n->connect(main);
  imu_bus_ = hw_.imu.separate_channel ? imu : nullptr;
  imu_->connect(imu_bus_ ? *imu_bus_ : main);
}

void X2Nodes::power_on(Time now) {
  for (auto& n : nodes_) n->boot(now);
}

SlaveNode& X2Nodes::node(NodeId id) {
  for (auto& n : nodes_)
    if (n->node_id() == id) return *n;
  throw std::invalid_argument("X2Nodes '" + hw_.name + "': no node " + std::to_string(id));
}

void X2Nodes::handle(const can::Frame& f, Time now) {
  if (hw_.imu.present && !imu_bus_ && imu_->handle(f)) return;
  const bool sync =
      mode_ == NodesMode::Lockstep && !f.extended && f.id == canopen::cob::kSync && f.dlc <= 1;
  // The plant first, so the TPDOs this SYNC triggers carry the state at its end.
  if (sync) step_plant(now);
  for (auto& n : nodes_) n->handle(f, now);
  if (sync) count_cycle();
  publish_drive_states();
}

void X2Nodes::advance(Time now) {
  step_plant(now);
  tick(now);
  count_cycle();
}

void X2Nodes::tick(Time now) {
  for (auto& n : nodes_) n->tick(now);
  publish_drive_states();
}

void X2Nodes::publish_drive_states() {
  for (int j = 0; j < dev::kJoints; ++j)
    drive_state_[j].store(nodes_[j]->cia402()->state(), std::memory_order_relaxed);
}

void X2Nodes::count_cycle() {
  std::uint32_t b = burst_cycles_.load(std::memory_order_relaxed);
  if (b > 0) burst_cycles_.store(b - 1, std::memory_order_relaxed);
}

Vec4 X2Nodes::commanded_torque(Time now) {
  using canopen::ModeOfOperation;
  Vec4 u = Vec4::Zero();
  const double dt = std::chrono::duration<double>(now - last_step_).count();
  for (int j = 0; j < dev::kJoints; ++j) {
    SlaveNode& n = *nodes_[j];
    canopen::Cia402Device& d = *n.cia402();
    if (d.state() == Cia402State::QuickStopActive) d.quick_stop_done();  // zero torque: stopped
    const ModeOfOperation mode = d.mode();
    const bool torque_mode =
        mode == ModeOfOperation::CyclicSyncTorque || mode == ModeOfOperation::ProfileTorque;
    if (d.state() != Cia402State::OperationEnabled || !torque_mode) {
      ramped_units_[j] = 0;
      continue;
    }
    const double limit = n.value<std::uint16_t>(cia402::kMaxTorque, 0);
    double target = n.value<std::int16_t>(cia402::kTargetTorque, 0);
    target = target > limit ? limit : target < -limit ? -limit : target;
    // Profile torque ramps to its target at 0x6087 (per mille of rated torque per second, the
    // torque unit per second); 0 here means no ramp.
    const auto slope = n.value<std::uint32_t>(cia402::kTorqueSlope, 0);
    if (mode == ModeOfOperation::ProfileTorque && slope != 0 && dt > 0) {
      const double step = slope * dt;
      double& r = ramped_units_[j];
      r = target > r + step ? r + step : target < r - step ? r - step : target;
      target = r;
    } else {
      ramped_units_[j] = target;
    }
    // (the order of dev::torque_units_to_nm, so that the plant sees the same bits)
    u[j] = hw_.drives[j].sign * target * hw_.drives[j].torque_unit();
  }
  last_step_ = now;
  return u;
}

void X2Nodes::step_plant(Time now) {
  applied_ = commanded_torque(now);
  exo_.step(applied_);
  ++steps_;
  write_objects();
}

void X2Nodes::write_objects() {
  const SimulatedSensors& s = exo_.sensors();
  for (int j = 0; j < dev::kJoints; ++j) {
    SlaveNode& n = *nodes_[j];
    const dev::DriveMapping& m = hw_.drives[j];
    // The drive's own zero is the description's plus the plant's encoder offset.
    const auto encoder_offset = static_cast<std::int32_t>(exo_.config().sensors.encoder_offset[j]);
    n.set_value<std::int32_t>(cia402::kPositionActual, 0,
                              dev::rad_to_counts(s.joint_position[j], m) + encoder_offset);
    n.set_value<std::int32_t>(cia402::kVelocityActual, 0,
                              dev::rad_s_to_velocity_units(s.joint_velocity[j], m));
    n.set_value<std::int16_t>(cia402::kTorqueActual, 0,
                              dev::nm_to_torque_units(s.motor_torque[j], m));
    // The plant's strain reading is calibrated with the nominal offset (its offset error in):
    // encode it back to raw with that same nominal calibration.
    SlaveNode& g = *nodes_[kStrainBase + j];
    g.set_value<std::int32_t>(hw_.strain_pdo.value_index, 1,
                              dev::nm_to_strain_raw(s.strain_torque[j], hw_.strain[j]));
  }
  for (int f = 0; f < dev::kFeet; ++f)
    nodes_[kFootBase + f]->set_value<std::int32_t>(
        hw_.foot_pdo.value_index, 1, dev::detail::saturate_round<std::int32_t>(s.foot_force[f]));
  if (hw_.handle.present) {
    SlaveNode& h = *nodes_[kHandleIndex];
    for (int b = 0; b < dev::kButtons; ++b)
      h.set_value<std::uint8_t>(hw_.handle.value_index, static_cast<std::uint8_t>(b + 1),
                                s.buttons[b] ? 1 : 0);
  }
  dev::technaid::ImuSample imu;
  const Eigen::Quaterniond& q = s.imu_orientation;
  imu.quaternion = {static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z()),
                    static_cast<float>(q.w())};
  imu.gyro = {static_cast<float>(s.imu_gyro.x()), static_cast<float>(s.imu_gyro.y()),
              static_cast<float>(s.imu_gyro.z())};
  imu_->set_sample(imu);
}

// ---------------------------------------------------------------- fault injection

void X2Nodes::raise_emcy(NodeId id, std::uint16_t code, std::uint8_t error_register) {
  node(id).raise_emcy(code, error_register);
}

canopen::SlaveNode& X2Nodes::drive_node(int joint, const char* what) {
  if (joint < 0 || joint >= dev::kJoints)
    throw std::invalid_argument(std::string("X2Nodes: ") + what + ": joint must be 0..3");
  return *nodes_[joint];
}

void X2Nodes::raise_drive_fault(int joint, std::uint16_t code, bool persistent) {
  drive_node(joint, "raise_drive_fault")
      .raise_fault(code, canopen::error_register::kCurrent, clock_.now(), persistent);
}

void X2Nodes::clear_drive_fault(int joint) {
  drive_node(joint, "clear_drive_fault").cia402()->clear_fault_cause();
}

void X2Nodes::set_random_frame_loss(double p) {
  if (!(p >= 0 && p <= 1))
    throw std::invalid_argument("X2Nodes: frame loss probability must be in [0, 1]");
  loss_probability_ = p;
}

void X2Nodes::lose_frames(std::uint32_t cycles, NodeId node) {
  burst_node_ = node;
  burst_cycles_ = cycles;
}

}  // namespace exodyad::sim
