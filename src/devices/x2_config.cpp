#include "devices/x2_config.hpp"

#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

#include "model/names.hpp"

namespace exodyad::devices {

namespace {

class Checker {
 public:
  explicit Checker(const X2Config& c) : name_(c.name) {}
  template <class T>
  void require(bool ok, const std::string& field, const char* reason, T got) const {
    if (ok) return;
    std::ostringstream m;
    m << "X2 '" << name_ << "': " << field << ": " << reason << " (got " << got << ")";
    throw std::invalid_argument(m.str());
  }
  void node(NodeId id, const std::string& field, std::set<unsigned>& used) const {
    require(canopen::valid_node_id(id), field, "node id must be 1..127", unsigned{id});
    require(used.insert(id).second, field, "node id used twice", unsigned{id});
  }

 private:
  std::string name_;
};

std::string indexed(const char* field, int i) {
  return std::string(field) + "[" + std::to_string(i) + "]";
}

}  // namespace

void X2Config::validate() const {
  const Checker c(*this);
  std::set<unsigned> used;
  c.node(master_node, "master_node", used);
  for (int j = 0; j < kJoints; ++j) c.node(drive_nodes[j], indexed("drive_nodes", j), used);
  for (int j = 0; j < kJoints; ++j) c.node(strain_nodes[j], indexed("strain_nodes", j), used);
  for (int f = 0; f < kFeet; ++f) c.node(foot_nodes[f], indexed("foot_nodes", f), used);
  if (handle.present) c.node(handle.node, "handle.node", used);

  for (int j = 0; j < kJoints; ++j) {
    const DriveMapping& d = drives[j];
    const std::string f = indexed("drives", j);
    c.require(std::isfinite(d.encoder_counts_per_rev) && d.encoder_counts_per_rev > 0,
              f + ".encoder_counts_per_rev", "must be > 0", d.encoder_counts_per_rev);
    c.require(std::isfinite(d.gear_ratio) && d.gear_ratio > 0, f + ".gear_ratio", "must be > 0",
              d.gear_ratio);
    c.require(d.sign == 1 || d.sign == -1, f + ".sign", "must be +1 or -1", d.sign);
    c.require(std::isfinite(d.velocity_unit) && d.velocity_unit > 0, f + ".velocity_unit",
              "must be > 0", d.velocity_unit);
    c.require(std::isfinite(d.motor_rated_torque) && d.motor_rated_torque > 0,
              f + ".motor_rated_torque", "must be > 0", d.motor_rated_torque);
    c.require(std::isfinite(drive_torque_limit) && drive_torque_limit >= 0 &&
                  drive_torque_limit / d.torque_unit() <= 65535.0,
              "drive_torque_limit", "must be >= 0 and at most 65535 torque units",
              drive_torque_limit);
    const StrainGaugeCalibration& s = strain[j];
    c.require(std::isfinite(s.offset_raw), indexed("strain", j) + ".offset_raw", "must be finite",
              s.offset_raw);
    c.require(std::isfinite(s.scale) && s.scale != 0, indexed("strain", j) + ".scale",
              "must be finite and nonzero", s.scale);
  }
  c.require(quick_stop_option >= -1 && quick_stop_option <= 8, "quick_stop_option",
            "must be -1 (drive default) or a CiA 402 option code 0..8", quick_stop_option);
  const int abort = drive_setup.abort_connection_option;
  c.require(abort != 0, "drive_setup.abort_connection_option",
            "0 (no action) would leave every drive applying its last torque after the engine "
            "died; use 1 (fault), 2 (disable voltage) or 3 (quick stop)",
            abort);
  c.require(abort >= -1 && abort <= 3, "drive_setup.abort_connection_option",
            "must be -1 (not written), 1 (fault), 2 (disable voltage) or 3 (quick stop)", abort);
  c.require(drive_setup.error_behaviour >= -1 && drive_setup.error_behaviour <= 2,
            "drive_setup.error_behaviour",
            "must be -1 (not written), 0 (pre-operational), 1 (no change) or 2 (stopped)",
            drive_setup.error_behaviour);
  c.require(std::isfinite(strain_zeroing_time) && strain_zeroing_time > 0, "strain_zeroing_time",
            "must be > 0 s", strain_zeroing_time);
  c.require(std::isfinite(foot_offset_raw), "foot_offset_raw", "must be finite", foot_offset_raw);
  c.require(std::isfinite(foot_scale) && foot_scale != 0, "foot_scale", "must be nonzero",
            foot_scale);
  c.require(std::isfinite(foot_contact_threshold), "foot_contact_threshold", "must be finite",
            foot_contact_threshold);
  for (const SensorPdo* p : {&strain_pdo, &foot_pdo}) {
    const std::string f = p == &strain_pdo ? "strain_pdo" : "foot_pdo";
    c.require(
        p->transmission_type >= 1 && (p->transmission_type <= 240 || p->transmission_type >= 0xFE),
        f + ".transmission_type", "must be 1..240 (every n-th SYNC), 254 or 255",
        unsigned{p->transmission_type});
  }
  if (handle.present) {
    c.require(handle.dead_man_button >= -1 && handle.dead_man_button < kButtons,
              "handle.dead_man_button", "must be -1 (none) or 0..3 (red, blue, yellow, green)",
              handle.dead_man_button);
    c.require(handle.estop_button >= -1 && handle.estop_button < kButtons, "handle.estop_button",
              "must be -1 (none) or 0..3 (red, blue, yellow, green)", handle.estop_button);
    c.require(handle.estop_button < 0 || handle.estop_button != handle.dead_man_button,
              "handle.estop_button", "must differ from handle.dead_man_button",
              handle.estop_button);
    c.require(handle.transmission_type >= 1 &&
                  (handle.transmission_type <= 240 || handle.transmission_type >= 0xFE),
              "handle.transmission_type", "must be 1..240, 254 or 255",
              unsigned{handle.transmission_type});
  }
  if (imu.present) {
    c.require(imu.network_id + 16u <= 0x7FF, "imu.network_id", "reply id (id + 16) above 0x7FF",
              imu.network_id);
    c.require(imu.poll_id <= 0x7FF, "imu.poll_id", "must be an 11-bit id", imu.poll_id);
    c.require(imu.reply_timeout_ms > 0, "imu.reply_timeout_ms", "must be > 0",
              imu.reply_timeout_ms);
    if (!imu.separate_channel) {
      // Sharing the CANopen bus: stay below 0x080 (SYNC/EMCY) where the predefined connection
      // set has nothing but NMT (0x000).
      c.require(imu.network_id + 16u < 0x80 && imu.network_id != 0, "imu.network_id",
                "on the main bus the IMU's ids must lie in 0x001..0x07F", imu.network_id);
      c.require(imu.poll_id < 0x80 && imu.poll_id != 0, "imu.poll_id",
                "on the main bus the IMU's ids must lie in 0x001..0x07F", imu.poll_id);
    }
  }
  const HeartbeatTiming& h = heartbeat;
  c.require(h.master_period_ms > 0, "heartbeat.master_period_ms",
            "must be > 0 (the drives supervise the master)", h.master_period_ms);
  c.require(h.drive_consumer_ms == 0 || h.drive_consumer_ms > h.master_period_ms,
            "heartbeat.drive_consumer_ms", "must exceed heartbeat.master_period_ms (or be 0)",
            h.drive_consumer_ms);
  c.require(h.node_period_ms == 0 || h.master_consumer_ms > h.node_period_ms,
            "heartbeat.master_consumer_ms", "must exceed heartbeat.node_period_ms",
            h.master_consumer_ms);
  const StartupTiming& s = startup;
  c.require(s.boot_timeout_ms > 0, "startup.boot_timeout_ms", "must be > 0", s.boot_timeout_ms);
  c.require(s.sdo_timeout_ms > 0, "startup.sdo_timeout_ms", "must be > 0", s.sdo_timeout_ms);
  c.require(s.switch_on_timeout_ms > 0, "startup.switch_on_timeout_ms", "must be > 0",
            s.switch_on_timeout_ms);
  c.require(s.transition_timeout_ms > 0, "startup.transition_timeout_ms", "must be > 0",
            s.transition_timeout_ms);
}

const char* to_string(DriveMode mode) {
  return mode == DriveMode::ProfileTorque ? "profile_torque" : "cst";
}

const char* to_string(PdoLayout layout) {
  return layout == PdoLayout::Factory ? "factory" : "compact";
}

canopen::ModeOfOperation mode_of_operation(DriveMode mode) {
  return mode == DriveMode::ProfileTorque ? canopen::ModeOfOperation::ProfileTorque
                                          : canopen::ModeOfOperation::CyclicSyncTorque;
}

const char* to_string(NodeRole role) {
  switch (role) {
    case NodeRole::Master:
      return "master";
    case NodeRole::Drive:
      return "drive";
    case NodeRole::StrainGauge:
      return "strain gauge";
    case NodeRole::Foot:
      return "foot sensor";
    case NodeRole::Handle:
      return "handle";
    case NodeRole::Imu:
      return "IMU";
    case NodeRole::Unknown:
      break;
  }
  return "unknown node";
}

const char* joint_name(int joint) { return model::joint_text(joint); }

const char* foot_name(int foot) { return foot == 0 ? "left foot" : foot == 1 ? "right foot" : "?"; }

NodeInfo node_info(const X2Config& c, NodeId node) {
  if (node == c.master_node) return {NodeRole::Master, -1};
  for (int j = 0; j < kJoints; ++j) {
    if (c.drive_nodes[j] == node) return {NodeRole::Drive, j};
    if (c.strain_nodes[j] == node) return {NodeRole::StrainGauge, j};
  }
  for (int f = 0; f < kFeet; ++f)
    if (c.foot_nodes[f] == node) return {NodeRole::Foot, f};
  if (c.handle.present && c.handle.node == node) return {NodeRole::Handle, -1};
  return {};
}

std::string describe_node(const X2Config& c, NodeId node) {
  const NodeInfo i = node_info(c, node);
  std::string s = "node " + std::to_string(node) + " (" + to_string(i.role);
  if (i.role == NodeRole::Drive || i.role == NodeRole::StrainGauge)
    s += std::string(", ") + joint_name(i.index);
  else if (i.role == NodeRole::Foot)
    s += std::string(", ") + foot_name(i.index);
  return s + ")";
}

}  // namespace exodyad::devices
