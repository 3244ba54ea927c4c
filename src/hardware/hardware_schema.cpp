// Every key of a hardware description (hardware.hpp), in the order man/exodyad-hw.5 lists them.
// Units are the files' (degrees, cm only where staff think in them; the drive and sensor units
// of the X2 as docs/hardware.md gives them); defaults are whatever the engine's structs hold.
#include <numbers>
#include <tuple>

#include "hardware/hardware_registrar.hpp"
#include "sim/user_profile.hpp"

namespace exodyad::script::hwkeys {
namespace {

using engine::DyadConfig;
using engine::ExoConfig;
using std::numbers::pi;

constexpr double kDeg = pi / 180.0;
constexpr double kInf = std::numeric_limits<double>::infinity();

const std::vector<std::string> kJoints{"left_hip", "left_knee", "right_hip", "right_knee"};
const std::vector<std::string> kCoords{"backpack", "left_hip", "left_knee", "right_hip",
                                       "right_knee"};
const std::vector<std::string> kFeet{"left", "right"};

Num positive(const char* unit, double to_si = 1) {
  return {.unit = unit, .to_si = to_si, .min = 0, .min_exclusive = true};
}
Num at_least(const char* unit, double min, double to_si = 1) {
  return {.unit = unit, .to_si = to_si, .min = min};
}
Num any(const char* unit, double to_si = 1) { return {.unit = unit, .to_si = to_si}; }
Num range(const char* unit, double min, double max, double to_si = 1) {
  return {.unit = unit, .to_si = to_si, .min = min, .max = max};
}
Num integer(const char* unit, double min, double max) {
  return {.unit = unit, .min = min, .max = max, .integer = true};
}
Num node_id() { return integer("", 1, 127); }
Num millis() { return integer("ms", 0, 65535); }

// ---------------------------------------------------------------- the X2 and its controller

void segment(Reg<model::SegmentInertia>& r, bool required) {
  const auto n = [required](Num x) {
    x.required = required;
    return x;
  };
  r.number(
      "mass", n(at_least("kg", 0)), "segment mass",
      [](model::SegmentInertia & s) -> auto& { return s.mass; });
  r.number(
      "com_along", n(any("m")),
      "COM from the proximal joint along the segment (backpack: up the trunk)",
      [](model::SegmentInertia & s) -> auto& { return s.com_along; });
  r.number(
      "com_normal", n(any("m")), "COM perpendicular to the segment, anterior positive",
      [](model::SegmentInertia & s) -> auto& { return s.com_normal; });
  r.number(
      "inertia_com", n(at_least("kg m^2", 0)), "moment of inertia about the COM",
      [](model::SegmentInertia & s) -> auto& { return s.inertia_com; });
}

// Overrides of the URDF: lengths, inertial values (replacing), payloads (added).
void model_overrides(Reg<model::ModelParameters>& r, bool payloads, bool rotor) {
  r.optional_number(
      "thigh_length", positive("m"), "the URDF's",
      "hip-to-knee length, both legs (0.37..0.40 m are in use across devices)",
      [](model::ModelParameters & p) -> auto& { return p.thigh_length; });
  r.optional_number(
      "shank_length", positive("m"), "the URDF's", "knee-to-ankle length, both legs",
      [](model::ModelParameters & p) -> auto& { return p.shank_length; });
  using P = model::ModelParameters;
  using S = model::SegmentInertia;
  const auto optional_segment = [&](const char* key, std::optional<S> P::*member, const char* doc) {
    r.table<S>(
        key, doc,
        [member](P& p) -> S& {
          if (!(p.*member)) (p.*member).emplace();
          return *(p.*member);
        },
        [](Reg<S>& s) { segment(s, true); }, true,
        [member](const P& p) -> const S* { return p.*member ? &*(p.*member) : nullptr; });
  };
  optional_segment("backpack", &P::backpack,
                   "replaces the URDF's backpack inertia (all four keys; CORC's X2: 10.3 kg)");
  optional_segment("thigh", &P::thigh, "replaces the URDF's thigh inertia, both legs");
  optional_segment("shank", &P::shank, "replaces the URDF's shank and foot inertia, both legs");
  if (payloads) {
    const auto payload = [&](const char* key, S P::*member, const char* doc) {
      r.table<S>(
          key, doc, [member](P& p) -> S& { return p.*member; },
          [](Reg<S>& s) { segment(s, false); });
    };
    payload("backpack_payload", &P::backpack_payload,
            "a rigid body added to the backpack (a battery, a harness)");
    payload("thigh_payload", &P::thigh_payload, "added to each thigh");
    payload("shank_payload", &P::shank_payload, "added to each shank");
  }
  if (rotor)
    r.per(
        "rotor_inertia", kJoints, at_least("kg m^2", 0),
        "reflected rotor inertia per joint, in WECC and the estimator (CORC's X2: 1.9)",
        [](P & p) -> auto& { return p.rotor_inertia; });
}

void drive(Reg<devices::DriveMapping>& r) {
  using D = devices::DriveMapping;
  r.number(
      "encoder_counts_per_rev", positive("counts"), "encoder counts per motor revolution",
      [](D & d) -> auto& { return d.encoder_counts_per_rev; });
  r.number(
      "gear_ratio", positive(""), "motor revolutions per joint revolution",
      [](D & d) -> auto& { return d.gear_ratio; });
  r.number(
      "sign", integer("", -1, 1),
      "+1: the drive's counts grow with anatomical flexion, -1: the opposite",
      [](D & d) -> auto& { return d.sign; });
  r.number(
      "offset_counts", integer("counts", -2147483648.0, 2147483647.0),
      "encoder counts at anatomical zero", [](D & d) -> auto& { return d.offset_counts; });
  r.number(
      "velocity_unit", positive("counts/s"), "counts/s per drive velocity unit (0x606C)",
      [](D & d) -> auto& { return d.velocity_unit; });
  r.number(
      "motor_rated_torque", positive("Nm"),
      "rated motor torque; the drive's torque unit is 1/1000 of it times the gear ratio",
      [](D & d) -> auto& { return d.motor_rated_torque; });
}

void sensor_pdo(Reg<devices::SensorPdo>& r) {
  using S = devices::SensorPdo;
  r.boolean(
      "configure", "write the TPDO's mapping and transmission type at start-up (SDO)",
      [](S & s) -> auto& { return s.configure; });
  r.number(
      "transmission_type", integer("", 1, 255),
      "1..240: every n-th SYNC, 254/255: the node's own rate",
      [](S & s) -> auto& { return s.transmission_type; });
  r.number(
      "value_index", integer("", 0x1000, 0xFFFF),
      "object holding the two int32 values (sub 1 is used; 0x6402 = 25602, an assumption)",
      [](S & s) -> auto& { return s.value_index; });
}

const std::vector<std::pair<std::string, int>> kButtons{
    {"none", -1}, {"red", 0}, {"blue", 1}, {"yellow", 2}, {"green", 3}};

void x2(Reg<ExoConfig>& r) {
  using E = ExoConfig;
  r.string(
      "name", "\"A\" or \"B\"", "what messages and the log call this exo",
      [](E& e, const std::string& v) { e.hw.name = v; }, [](const E& e) { return e.hw.name; });
  r.string(
      "can_interface", "\"simulated\" if the dyad is simulated, else required",
      "SocketCAN interface of the drives and sensors (can0, vcan0), or \"simulated\"",
      [](E& e, const std::string& v) { e.hw.can_interface = v; },
      [](const E& e) { return e.hw.can_interface; });
  r.string(
      "imu_interface",
      "\"simulated\" if the dyad is simulated, else required with imu.separate_channel",
      "SocketCAN interface of the backpack IMU when it has its own channel",
      [](E& e, const std::string& v) { e.hw.imu_interface = v; },
      [](const E& e) { return e.hw.imu_interface; });
  r.number(
      "bitrate", integer("bit/s", 10000, 1000000), "bit rate of this exo's channels",
      [](E & e) -> auto& { return e.bitrate; });

  r.number(
      "master_node", node_id(), "the engine's own node id (80 in current CORC)",
      [](E & e) -> auto& { return e.hw.master_node; });
  r.per(
      "drive_nodes", kJoints, node_id(), "node ids of the joint drives",
      [](E & e) -> auto& { return e.hw.drive_nodes; });
  r.per(
      "strain_nodes", kJoints, node_id(), "node ids of the joint strain gauges",
      [](E & e) -> auto& { return e.hw.strain_nodes; });
  r.per(
      "foot_nodes", kFeet, node_id(), "node ids of the foot sensors",
      [](E & e) -> auto& { return e.hw.foot_nodes; });

  r.table<E>(
      "drives", "drive mapping per joint (counts, sign, offset, units)",
      [](E& e) -> E& { return e; },
      [](Reg<E>& d) {
        for (int j = 0; j < 4; ++j)
          d.table<devices::DriveMapping>(
              kJoints[j], "", [j](E & e) -> auto& { return e.hw.drives[j]; }, drive);
      });
  r.number(
      "drive_torque_limit", at_least("Nm", 0),
      "drive torque limit written to 0x6072 at start-up (0: not written)",
      [](E & e) -> auto& { return e.hw.drive_torque_limit; });
  r.number(
      "quick_stop_option", integer("", -1, 8),
      "quick-stop option code written to 0x605A (-1: the drive's default)",
      [](E & e) -> auto& { return e.hw.quick_stop_option; });

  r.table<devices::DriveSetup>(
      "drive_setup",
      "what start-up writes to every drive and reads back (exodyad-hw(5), COMMISSIONING)",
      [](E & e) -> auto& { return e.hw.drive_setup; },
      [](Reg<devices::DriveSetup>& d) {
        using D = devices::DriveSetup;
        d.choice<devices::DriveMode>(
            "drive_mode",
            {{"profile_torque", devices::DriveMode::ProfileTorque},
             {"cst", devices::DriveMode::CyclicSyncTorque}},
            "0x6060: profile torque (4, as CORC runs the X2) or cyclic synchronous torque (10)",
            [](D & x) -> auto& { return x.drive_mode; });
        d.choice<devices::PdoLayout>(
            "pdo_layout",
            {{"factory", devices::PdoLayout::Factory}, {"compact", devices::PdoLayout::Compact}},
            "keep and check the drive's factory mapping (5 frames per cycle), or remap it "
            "compactly "
            "(3)",
            [](D & x) -> auto& { return x.pdo_layout; });
        d.number(
            "abort_connection_option", integer("", -1, 3),
            "0x6007 on losing the engine's heartbeat: 1 fault, 2 disable voltage, 3 quick "
            "stop; -1 keeps the drive's (0 is refused)",
            [](D & x) -> auto& { return x.abort_connection_option; });
        d.number(
            "error_behaviour", integer("", -1, 2),
            "0x1029:1 on a communication error: 0 pre-operational, 1 no change, 2 stopped; -1 "
            "keeps the drive's",
            [](D & x) -> auto& { return x.error_behaviour; });
      });

  r.table<E>(
      "strain", "strain-gauge calibration per joint: torque = (raw - offset_raw) x scale",
      [](E& e) -> E& { return e; },
      [](Reg<E>& s) {
        for (int j = 0; j < 4; ++j)
          s.table<devices::StrainGaugeCalibration>(
              kJoints[j], "", [j](E & e) -> auto& { return e.hw.strain[j]; },
              [](Reg<devices::StrainGaugeCalibration>& c) {
                using C = devices::StrainGaugeCalibration;
                c.number(
                    "offset_raw", any("raw"), "raw reading at zero torque (re-measured)",
                    [](C & g) -> auto& { return g.offset_raw; });
                c.number(
                    "scale", any("Nm/raw"), "Nm per raw unit, signed (anatomical)",
                    [](C & g) -> auto& { return g.scale; });
              });
      });
  r.table<devices::SensorPdo>(
      "strain_pdo", "the strain gauges' TPDO", [](E & e) -> auto& { return e.hw.strain_pdo; },
      sensor_pdo);
  r.number(
      "strain_zeroing_time", positive("s"), "strain gauges averaged unloaded at start-up",
      [](E & e) -> auto& { return e.hw.strain_zeroing_time; });
  r.per(
      "home_posture", kJoints, range("deg", -40, 120, kDeg),
      "the posture held for calibrate home (encoder offsets)",
      [](E & e) -> auto& { return e.hw.home_posture; });
  r.boolean(
      "strain_internal_calibration",
      "the gauges' nodes calibrate themselves on an SDO upload of 0x7050:FF (calibrate strain)",
      [](E & e) -> auto& { return e.hw.strain_internal_calibration; });

  r.table<devices::SensorPdo>(
      "foot_pdo", "the foot sensors' TPDO", [](E & e) -> auto& { return e.hw.foot_pdo; },
      sensor_pdo);
  r.number(
      "foot_offset_raw", any("raw"), "foot sensor reading unloaded",
      [](E & e) -> auto& { return e.hw.foot_offset_raw; });
  r.number(
      "foot_scale", any(""), "sensor units per raw unit",
      [](E & e) -> auto& { return e.hw.foot_scale; });
  r.number(
      "foot_contact_threshold", any("raw"), "contact above this many raw units over the offset",
      [](E & e) -> auto& { return e.hw.foot_contact_threshold; });

  r.table<devices::HandleConfig>(
      "handle", "the handle's buttons (node 9)", [](E & e) -> auto& { return e.hw.handle; },
      [](Reg<devices::HandleConfig>& h) {
        using H = devices::HandleConfig;
        h.boolean(
            "present", "the exo has a handle node", [](H & x) -> auto& { return x.present; });
        h.number(
            "node", node_id(), "its node id", [](H & x) -> auto& { return x.node; });
        h.choice<int>(
            "dead_man_button", kButtons, "the dead-man switch",
            [](H & x) -> auto& { return x.dead_man_button; });
        h.choice<int>(
            "estop_button", kButtons, "the emergency stop",
            [](H & x) -> auto& { return x.estop_button; });
        h.number(
            "value_index", integer("", 0x1000, 0xFFFF),
            "object of the four button bytes (0x6000 = 24576, an assumption)",
            [](H & x) -> auto& { return x.value_index; });
        h.boolean(
            "configure", "write its TPDO at start-up", [](H & x) -> auto& { return x.configure; });
        h.number(
            "transmission_type", integer("", 1, 255), "as strain_pdo.transmission_type",
            [](H & x) -> auto& { return x.transmission_type; });
      });
  r.table<devices::ImuConfig>(
      "imu", "the backpack IMU (Technaid, raw CAN)", [](E & e) -> auto& { return e.hw.imu; },
      [](Reg<devices::ImuConfig>& m) {
        using I = devices::ImuConfig;
        m.boolean(
            "present", "the exo has a backpack IMU", [](I & x) -> auto& { return x.present; });
        m.boolean(
            "separate_channel", "the IMU has its own CAN channel (imu_interface)",
            [](I & x) -> auto& { return x.separate_channel; });
        m.number(
            "network_id", integer("", 0, 0x7EF), "its id; it replies on id + 16",
            [](I & x) -> auto& { return x.network_id; });
        m.number(
            "poll_id", integer("", 0, 0x7FF), "where the per-tick poll goes (0x3F broadcast)",
            [](I & x) -> auto& { return x.poll_id; });
        m.boolean(
            "set_mode_at_start_up", "send stop, then the quaternion and gyro mode",
            [](I & x) -> auto& { return x.set_mode_at_start_up; });
        m.number(
            "reply_timeout_ms", integer("ms", 1, 65535), "start-up wait for its first reply",
            [](I & x) -> auto& { return x.reply_timeout_ms; });
      });
  r.table<devices::HeartbeatTiming>(
      "heartbeat", "heartbeat supervision (CiA 301)", [](E & e) -> auto& { return e.hw.heartbeat; },
      [](Reg<devices::HeartbeatTiming>& h) {
        using H = devices::HeartbeatTiming;
        h.number(
            "master_period_ms", millis(), "the engine's own heartbeat",
            [](H & x) -> auto& { return x.master_period_ms; });
        h.number(
            "drive_consumer_ms", millis(),
            "the drives stop by themselves this long after the engine's last heartbeat (0: off)",
            [](H & x) -> auto& { return x.drive_consumer_ms; });
        h.number(
            "node_period_ms", millis(), "every node's heartbeat (0x1017)",
            [](H & x) -> auto& { return x.node_period_ms; });
        h.number(
            "master_consumer_ms", millis(), "the engine's timeout per node",
            [](H & x) -> auto& { return x.master_consumer_ms; });
      });
  r.table<devices::StartupTiming>(
      "startup", "start-up timeouts (wall clock)", [](E & e) -> auto& { return e.hw.startup; },
      [](Reg<devices::StartupTiming>& s) {
        using S = devices::StartupTiming;
        s.number(
            "boot_timeout_ms", millis(), "every node's boot-up after NMT reset",
            [](S & x) -> auto& { return x.boot_timeout_ms; });
        s.number(
            "sdo_timeout_ms", millis(), "per SDO transfer",
            [](S & x) -> auto& { return x.sdo_timeout_ms; });
        s.number(
            "switch_on_timeout_ms", millis(), "all drives in Switched On after NMT start",
            [](S & x) -> auto& { return x.switch_on_timeout_ms; });
        s.number(
            "transition_timeout_ms", millis(), "each CiA 402 transition",
            [](S & x) -> auto& { return x.transition_timeout_ms; });
      });
  r.number(
      "max_missing_cycles", integer("cycles", 0, 1000),
      "a PDO missing for more consecutive ticks than this is a fault",
      [](E & e) -> auto& { return e.hw.max_missing_cycles; });

  r.table<model::ModelParameters>(
      "model", "the controller's model: overrides of the URDF for this device",
      [](E & e) -> auto& { return e.model; },
      [](Reg<model::ModelParameters>& m) { model_overrides(m, true, true); });

  r.table<control::EstimatorConfig>(
      "estimator", "signal conditioning and gait state", [](E & e) -> auto& { return e.estimator; },
      [](Reg<control::EstimatorConfig>& s) {
        using C = control::EstimatorConfig;
        s.choice<control::KinematicsMethod>(
            "kinematics",
            {{"kalman", control::KinematicsMethod::kKalman},
             {"filtered_difference", control::KinematicsMethod::kFilteredDifference}},
            "velocities and accelerations: Kalman filter on encoder and drive velocity, or the "
            "low-passed velocity's difference",
            [](C & c) -> auto& { return c.kinematics; });
        for (const auto& [key, member, what] :
             {std::tuple{"joint_noise", &C::joint_noise, "the joints' Kalman channels"},
              std::tuple{"pitch_noise", &C::pitch_noise, "the backpack pitch's Kalman channel"}}) {
          const auto m = member;
          s.table<control::KinematicChannelNoise>(
              key, what, [m](C & c) -> auto& { return c.*m; },
              [](Reg<control::KinematicChannelNoise>& n) {
                using N = control::KinematicChannelNoise;
                n.number(
                    "position", positive("rad"), "std of the position measurement",
                    [](N & x) -> auto& { return x.position; });
                n.number(
                    "velocity", positive("rad/s"), "std of the velocity measurement",
                    [](N & x) -> auto& { return x.velocity; });
                n.number(
                    "jerk_density", positive("rad/s^3/sqrt(Hz)"),
                    "white-jerk density: the filter's bandwidth",
                    [](N & x) -> auto& { return x.jerk_density; });
                n.number(
                    "impulse_gate", positive("std"),
                    "a velocity step beyond this many predicted std is an impact",
                    [](N & x) -> auto& { return x.impulse_gate; });
              });
        }
        s.number(
            "velocity_cutoff_hz", positive("Hz"),
            "low-pass of the joint velocities (filtered_difference)",
            [](C & c) -> auto& { return c.velocity_cutoff_hz; });
        s.number(
            "acceleration_cutoff_hz", positive("Hz"),
            "low-pass of the accelerations (filtered_difference)",
            [](C & c) -> auto& { return c.acceleration_cutoff_hz; });
        s.number(
            "interaction_cutoff_hz", positive("Hz"), "low-pass of the interaction-torque estimate",
            [](C & c) -> auto& { return c.interaction_cutoff_hz; });
        s.number(
            "impulse_hold_max", range("s", 0, 1),
            "longest hold of the interaction estimate through consecutive impulse ticks",
            [](C & c) -> auto& { return c.impulse_hold_max; });
        s.number(
            "pitch_torque_cutoff_hz", positive("Hz"),
            "low-pass of the wearer's torque on the backpack (kalman)",
            [](C & c) -> auto& { return c.pitch_torque_cutoff_hz; });
        s.choice<control::FlyingModel>(
            "flying_model",
            {{"hanging", control::FlyingModel::kHanging},
             {"blended", control::FlyingModel::kBlended}},
            "model with both feet off the ground", [](C & c) -> auto& { return c.flying_model; });
        s.table<control::GaitConfig>(
            "gait", "foot contact and heel strikes", [](C & c) -> auto& { return c.gait; },
            [](Reg<control::GaitConfig>& g) {
              using G = control::GaitConfig;
              g.number(
                  "contact_on", any("force units"), "contact above this foot force",
                  [](G & x) -> auto& { return x.contact_on; });
              g.number(
                  "contact_off", any("force units"), "lifted below this (hysteresis)",
                  [](G & x) -> auto& { return x.contact_off; });
              g.number(
                  "on_debounce", at_least("s", 0), "above contact_on this long first",
                  [](G & x) -> auto& { return x.on_debounce; });
              g.number(
                  "off_debounce", at_least("s", 0), "below contact_off this long first",
                  [](G & x) -> auto& { return x.off_debounce; });
              g.number(
                  "heel_strike_refractory", at_least("s", 0),
                  "no second heel strike of a leg within this",
                  [](G & x) -> auto& { return x.heel_strike_refractory; });
              g.number(
                  "stance_factor_time_constant", at_least("s", 0), "low-pass of the stance factor",
                  [](G & x) -> auto& { return x.stance_factor_time_constant; });
            });
        s.table<control::ImuMounting>(
            "imu", "how the IMU sits in the backpack", [](C & c) -> auto& { return c.imu; },
            [](Reg<control::ImuMounting>& m) {
              using M = control::ImuMounting;
              m.table<M>(
                  "backpack_in_imu", "unit quaternion of the backpack frame in the IMU frame",
                  [](M& x) -> M& { return x; },
                  [](Reg<M>& q) {
                    q.number(
                        "w", range("", -1, 1), "",
                        [](M & x) -> auto& { return x.backpack_in_imu.w(); });
                    q.number(
                        "x", range("", -1, 1), "",
                        [](M & x) -> auto& { return x.backpack_in_imu.x(); });
                    q.number(
                        "y", range("", -1, 1), "",
                        [](M & x) -> auto& { return x.backpack_in_imu.y(); });
                    q.number(
                        "z", range("", -1, 1), "",
                        [](M & x) -> auto& { return x.backpack_in_imu.z(); });
                  });
              m.number(
                  "pitch_offset", range("deg", -90, 90, kDeg),
                  "the IMU's pitch with the trunk upright (subtracted)",
                  [](M & x) -> auto& { return x.pitch_offset; });
            });
      });

  r.table<control::WeccConfig>(
      "wecc", "the interaction-torque controller (limits: the dyad's `limits`)",
      [](E & e) -> auto& { return e.wecc; },
      [](Reg<control::WeccConfig>& w) {
        using W = control::WeccConfig;
        w.per(
            "virtual_mass", kCoords, positive("kg m^2"), "virtual mass per coordinate",
            [](W & c) -> auto& { return c.virtual_mass; });
        w.per(
            "tracking_weight", kCoords, at_least("", 0), "weight per coordinate",
            [](W & c) -> auto& { return c.tracking_weight; });
        w.number(
            "regularization", positive(""), "weight on command changes (keeps the QP convex)",
            [](W & c) -> auto& { return c.regularization; });
        w.per(
            "torque_rate_max", kJoints, positive("Nm/s"), "largest motor torque change",
            [](W & c) -> auto& { return c.limits.torque_rate_max; });
        w.table<control::FrictionConfig>(
            "friction", "friction feed-forward (Coulomb and viscous)",
            [](W & c) -> auto& { return c.friction; },
            [](Reg<control::FrictionConfig>& f) {
              using F = control::FrictionConfig;
              f.per(
                  "viscous", kJoints, at_least("Nm s/rad", 0), "c0 per joint",
                  [](F & x) -> auto& { return x.viscous; });
              f.per(
                  "coulomb", kJoints, at_least("Nm", 0), "c1 per joint",
                  [](F & x) -> auto& { return x.coulomb; });
              f.number(
                  "velocity_threshold", positive("deg/s", kDeg),
                  "above it the Coulomb sign follows the motion, below it the intent",
                  [](F & x) -> auto& { return x.velocity_threshold; });
              f.number(
                  "intent_deadband", positive("Nm"), "intent over which the sign ramps",
                  [](F & x) -> auto& { return x.intent_deadband; });
              f.number(
                  "scale", range("", 0, 1), "fraction of the model compensated",
                  [](F & x) -> auto& { return x.scale; });
            });
        w.number(
            "range_horizon", at_least("s", 0), "look-ahead of the range limit (0: one tick)",
            [](W & c) -> auto& { return c.range_horizon; });
        w.choice<control::VmcLaw>(
            "vmc_law",
            {{"incremental", control::VmcLaw::kIncremental},
             {"absolute", control::VmcLaw::kAbsolute}},
            "virtual model control: incremental (stable with the wearer's inertia) or the "
            "paper's absolute form",
            [](W & c) -> auto& { return c.vmc_law; });
        w.number(
            "torque_feedback", {.min = 0, .max = 1, .max_exclusive = true},
            "beta of the incremental law: the share of the torque error fed back",
            [](W & c) -> auto& { return c.torque_feedback; });
        w.choice<control::TrackingMetric>(
            "tracking_metric",
            {{"torque", control::TrackingMetric::kTorque},
             {"acceleration", control::TrackingMetric::kAcceleration}},
            "the tracking error weighed in generalized forces or in accelerations",
            [](W & c) -> auto& { return c.tracking_metric; });
        w.choice<control::SolverKind>(
            "solver",
            {{"active_set", control::SolverKind::kActiveSet},
             {"ipopt", control::SolverKind::kIpopt}},
            "the QP solver; ipopt is the reference of the tests, for the simulated dyad on the "
            "stepped clock (--fast) only",
            [](W & c) -> auto& { return c.solver; });
        w.table<control::IpoptOptions>(
            "ipopt", "options of the Ipopt solver", [](W & c) -> auto& { return c.ipopt; },
            [](Reg<control::IpoptOptions>& i) {
              using I = control::IpoptOptions;
              i.number(
                  "max_iterations", integer("", 1, 10000), "per solve",
                  [](I & x) -> auto& { return x.max_iterations; });
              i.number(
                  "tolerance", positive(""), "Ipopt's tol",
                  [](I & x) -> auto& { return x.tolerance; });
              i.boolean(
                  "warm_start", "start from the last solution",
                  [](I & x) -> auto& { return x.warm_start; });
            });
      });
}

// ---------------------------------------------------------------- simulator

void plant(Reg<sim::SimulatedExoConfig>& r, int exo) {
  using P = sim::SimulatedExoConfig;
  r.string(
      "user", exo == 0 ? "the built-in paper user A" : "the built-in paper user B",
      "file of the simulated user (exodyad-hw(5) USER PROFILES), relative to the description",
      [](P&, const std::string&) {},  // hardware.cpp reads it from the table and loads it
      [](const P&) { return std::string(); });
  r.string(
      "urdf", "the dyad's urdf",
      "the plant's own URDF (a model error the controller does not know)",
      [](P& p, const std::string& v) { p.urdf = v; }, [](const P& p) { return p.urdf.string(); });
  r.table<model::ModelParameters>(
      "model", "the plant's own exo parameters (lengths and inertia; no payloads)",
      [](P & p) -> auto& { return p.exo; },
      [](Reg<model::ModelParameters>& m) { model_overrides(m, false, false); });
  r.number(
      "exo_mass_scale", positive(""), "multiplies every exo body's mass and inertia",
      [](P & p) -> auto& { return p.exo_mass_scale; });
  r.per(
      "rotor_inertia", kJoints, at_least("kg m^2", 0), "the plant's reflected rotor inertia",
      [](P & p) -> auto& { return p.rotor_inertia; });
  r.table<sim::FrictionModel>(
      "friction", "the plant's drive friction", [](P & p) -> auto& { return p.friction; },
      [](Reg<sim::FrictionModel>& f) {
        using F = sim::FrictionModel;
        f.per(
            "viscous", kJoints, at_least("Nm s/rad", 0), "c0 per joint",
            [](F & x) -> auto& { return x.viscous; });
        f.per(
            "coulomb", kJoints, at_least("Nm", 0), "c1 per joint",
            [](F & x) -> auto& { return x.coulomb; });
        f.number(
            "smoothing_velocity", positive("rad/s"), "Coulomb as c1 tanh(qd / v)",
            [](F & x) -> auto& { return x.smoothing_velocity; });
      });
  r.per(
      "motor_torque_max", kJoints, positive("Nm"), "the drives' saturation",
      [](P & p) -> auto& { return p.motor_torque_max; });
  r.per(
      "stop_min", kJoints, range("deg", -180, 180, kDeg), "mechanical end stops, lower",
      [](P & p) -> auto& { return p.stop_min; });
  r.per(
      "stop_max", kJoints, range("deg", -180, 180, kDeg), "mechanical end stops, upper",
      [](P & p) -> auto& { return p.stop_max; });
  r.number(
      "stop_stiffness", at_least("Nm/rad", 0), "end stop spring",
      [](P & p) -> auto& { return p.stop_stiffness; });
  r.number(
      "stop_damping", at_least("Nm s/rad", 0), "end stop damper",
      [](P & p) -> auto& { return p.stop_damping; });
  r.number(
      "belt_speed", at_least("km/h", 0, 1 / 3.6), "treadmill speed (the paper: 0.8 km/h)",
      [](P & p) -> auto& { return p.belt_speed; });
  r.number(
      "substeps", integer("", 1, 100), "integration substeps per control period",
      [](P & p) -> auto& { return p.substeps; });
  r.number(
      "initial_phase", {.unit = "cycles", .min = 0, .max = 1, .max_exclusive = true},
      "the user's gait phase at the start", [](P & p) -> auto& { return p.initial_phase; });
  r.boolean(
      "walking", "the user walks once start-up is done", [](P & p) -> auto& { return p.walking; });
  r.boolean(
      "user_active", "false: a limp user (no muscle or balance torque)",
      [](P & p) -> auto& { return p.user_active; });
  r.table<sim::SensorConfig>(
      "sensors", "sensor noise and offsets (quantization follows the exo's drive mapping)",
      [](P & p) -> auto& { return p.sensors; },
      [](Reg<sim::SensorConfig>& s) {
        using S = sim::SensorConfig;
        s.number(
            "velocity_noise", at_least("rad/s", 0), "std of the drives' velocity",
            [](S & x) -> auto& { return x.velocity_noise; });
        s.number(
            "strain_noise", at_least("Nm", 0), "std of the strain gauges",
            [](S & x) -> auto& { return x.strain_noise; });
        s.number(
            "strain_offset_spread", at_least("Nm", 0),
            "gauge offset errors, uniform within +-spread (zeroing finds them)",
            [](S & x) -> auto& { return x.strain_offset_spread; });
        s.number(
            "strain_limit", positive("Nm"), "the gauge amplifier's range",
            [](S & x) -> auto& { return x.strain_limit; });
        s.number(
            "foot_raw_per_newton", positive("raw/N"), "foot sensor gain",
            [](S & x) -> auto& { return x.foot_raw_per_newton; });
        s.number(
            "foot_noise", at_least("raw", 0), "std of the foot sensors",
            [](S & x) -> auto& { return x.foot_noise; });
        s.number(
            "imu_pitch_noise", at_least("rad", 0), "std of the IMU's pitch",
            [](S & x) -> auto& { return x.imu_pitch_noise; });
        s.number(
            "imu_gyro_noise", at_least("rad/s", 0), "std of the IMU's gyro",
            [](S & x) -> auto& { return x.imu_gyro_noise; });
        s.number(
            "imu_pitch_offset", any("rad"), "IMU mounting offset of the pitch",
            [](S & x) -> auto& { return x.imu_pitch_offset; });
        s.per(
            "strain_offset", kJoints, any("Nm"),
            "each gauge's offset error beyond the drawn one (exodyad calibrate finds it)",
            [](S & x) -> auto& { return x.strain_offset; });
        s.per(
            "encoder_offset", kJoints, integer("counts", -1e9, 1e9),
            "each drive's counts at anatomical zero beyond offset_counts (calibrate finds it)",
            [](S & x) -> auto& { return x.encoder_offset; });
        s.per(
            "strain_stuck", kJoints, integer("", 0, 1),
            "1: the gauge repeats one reading from power-on (a stuck gauge)",
            [](S & x) -> auto& { return x.strain_stuck; });
      });
  r.number(
      "serial_base", integer("", 0, 4294967040.0),
      "the nodes' serial numbers (0x1018:04) are this plus the node id",
      [](P & p) -> auto& { return p.serial_base; });
}

// The user's profile as text (the plant's `user` probe: the profile, not the file name).
std::string profile_text(const sim::UserProfile& u) {
  std::string out = u.name;
  for (const sim::UserProfileField& f : sim::user_profile_fields())
    out.append(1, ' ').append(f.name).append(1, '=').append(exact(u.*(f.member)));
  return out;
}

// ---------------------------------------------------------------- the dyad

void limits(Reg<SafetyLimits>& r, const std::string& prefix) {
  std::vector<std::string> done;
  for (const LimitField& f : limit_fields()) {
    const std::string path = f.path;
    if (path.rfind(prefix, 0) != 0) continue;
    const std::string rest = path.substr(prefix.size());
    const auto dot = rest.find('.');
    if (dot == std::string::npos) {
      Num n{.unit = f.unit,
            .to_si = f.to_si,
            .min = f.min,
            .max = f.max,
            .min_exclusive = f.min_exclusive};
      r.number_via(rest, n, f.doc, f.get, f.set);
      continue;
    }
    const std::string head = rest.substr(0, dot);
    if (std::find(done.begin(), done.end(), head) != done.end()) continue;
    done.push_back(head);
    r.table<SafetyLimits>(
        head, "limits of " + head, [](SafetyLimits& l) -> SafetyLimits& { return l; },
        [prefix, head](Reg<SafetyLimits>& sub) { limits(sub, prefix + head + "."); });
  }
}

Registry build() {
  Registry reg;
  const HW defaults = describe_dyad(DyadConfig{});
  Reg<HW> r(
      "hardware description", "", [](const HW& h) { return &h; }, defaults, reg.probes);
  r.string(
      "name", "the file's name without .lua", "what the dyad is called in the logs",
      [](HW& h, const std::string& v) { h.name = v; }, [](const HW&) { return std::string(); });
  r.string(
      "description", "none", "what this description is for",
      [](HW& h, const std::string& v) { h.description = v; },
      [](const HW&) { return std::string(); });
  r.schema.custom("simulated", "boolean", "true unless an exo names a CAN interface",
                  "both exos are the built-in simulated dyad (interfaces \"simulated\")",
                  [](HW& h, const ReadContext& c, int idx, const std::string& path) {
                    h.simulated = detail::read_boolean(c, idx, path);
                  });
  r.probe("simulated", [](const HW& h) { return std::string(h.simulated ? "true" : "false"); });
  r.number(
      "rate_hz", {.unit = "Hz", .min = 10, .max = 1000, .min_exclusive = true},
      "control rate of the loop (the paper: 333 Hz)",
      [](HW & h) -> auto& { return h.dyad.rate_hz; });
  r.number(
      "bus_load_ceiling", {.unit = "%", .min = 0, .max = 100, .min_exclusive = true},
      "start-up refuses a PDO layout loading any channel above this",
      [](HW & h) -> auto& { return h.dyad.bus_load_ceiling; });
  r.string(
      "urdf", "x2.urdf beside the description, else the installed hw/x2.urdf",
      "the X2's URDF for both exos, relative to the description",
      [](HW& h, const std::string& v) { h.dyad.urdf = v; },
      [](const HW& h) { return h.dyad.urdf.string(); });
  r.string(
      "feedback_reference",
      "reference/normative-ankle.csv beside the description, else the installed one",
      "recorded ankle path the visual feedback scales (hw/reference/README.md)",
      [](HW& h, const std::string& v) { h.feedback_reference = v; },
      [](const HW& h) { return h.feedback_reference.string(); });
  r.number(
      "calibration_max_age", positive("h", 3600),
      "run on real exos refuses a calibration step older than this (exodyad calibrate)",
      [](HW & h) -> auto& { return h.calibration_max_age; });
  r.schema.custom(
      "overrides", "table", "none",
      "real-exo safety bounds this description exceeds on purpose: each key path with the "
      "operator's reason, printed and logged at every run (exodyad-safety(7))",
      [](HW& h, const ReadContext& c, int idx, const std::string& path) {
        read_overrides(c, idx, path, h.dyad.safety_overrides);
      });
  r.probe("overrides", [](const HW& h) {
    std::string s;
    for (const engine::SafetyOverride& o : h.dyad.safety_overrides)
      s += (s.empty() ? "" : "; ") + o.key + "=" + o.reason;
    return s.empty() ? std::string("none") : s;
  });
  r.table<SafetyLimits>(
      "limits",
      "safety limits of both exos: WECC's bounds and the coupling's ranges; protocols may only "
      "tighten them",
      [](HW & h) -> auto& { return h.limits; }, [](Reg<SafetyLimits>& l) { limits(l, ""); });
  r.table<engine::SupervisorConfig>(
      "supervisor", "the safety supervisor's reactions",
      [](HW & h) -> auto& { return h.dyad.supervisor; },
      [](Reg<engine::SupervisorConfig>& s) {
        using S = engine::SupervisorConfig;
        s.choice<engine::StopMode>(
            "stop_mode",
            {{"zero_torque", engine::StopMode::kZeroTorque},
             {"damping", engine::StopMode::kDamping}},
            "how a stopped exo is held", [](S & x) -> auto& { return x.stop_mode; });
        s.number(
            "stop_damping", at_least("Nm s/rad", 0), "per joint, stop_mode \"damping\"",
            [](S & x) -> auto& { return x.stop_damping; });
        s.number(
            "abort_ramp_timeout", positive("s"), "an abort stops both exos after this anyway",
            [](S & x) -> auto& { return x.abort_ramp_timeout; });
        s.number(
            "enable_timeout", positive("s"), "drives must be Operation Enabled within this",
            [](S & x) -> auto& { return x.enable_timeout; });
        s.number(
            "drop_ramp_time", {.unit = "s", .min = 0, .max = 1, .min_exclusive = true},
            "level 1: the coupling's torques fade to zero within this",
            [](S & x) -> auto& { return x.drop_ramp_time; });
        s.number(
            "torque_margin", at_least("", 0),
            "measured motor torque trips beyond (1 + this) x limits.motor_torque",
            [](S & x) -> auto& { return x.torque_margin; });
        s.number(
            "velocity_margin", at_least("", 0),
            "measured velocity trips beyond (1 + this) x limits.velocity",
            [](S & x) -> auto& { return x.velocity_margin; });
        s.number(
            "power_margin", at_least("", 0),
            "measured power trips beyond (1 + this) x limits.power",
            [](S & x) -> auto& { return x.power_margin; });
        s.number(
            "range_margin", at_least("deg", 0, kDeg),
            "measured angle trips this far beyond limits.rom",
            [](S & x) -> auto& { return x.range_margin; });
        s.number(
            "tilt_max", positive("deg", kDeg), "|backpack pitch| beyond this: a fall",
            [](S & x) -> auto& { return x.tilt_max; });
        s.number(
            "tilt_rate_max", positive("deg/s", kDeg), "|backpack pitch rate| beyond this",
            [](S & x) -> auto& { return x.tilt_rate_max; });
        s.number(
            "strain_saturation", positive("Nm"),
            "a strain gauge at or beyond this is saturated (uncertain: the amplifier's range)",
            [](S & x) -> auto& { return x.strain_saturation; });
        s.number(
            "strain_saturation_samples", integer("samples", 1, 1000),
            "consecutive saturated samples before the fault",
            [](S & x) -> auto& { return x.strain_saturation_samples; });
        s.number(
            "strain_stuck_time", positive("s"),
            "a gauge's raw value unchanged this long while the joint moves: stuck",
            [](S & x) -> auto& { return x.strain_stuck_time; });
        s.number(
            "strain_stuck_motion", positive("deg", kDeg), "the motion meant by that",
            [](S & x) -> auto& { return x.strain_stuck_motion; });
        s.number(
            "max_overruns", integer("", 0, 31), "loop overruns tolerated per overrun_window",
            [](S & x) -> auto& { return x.max_overruns; });
        s.number(
            "overrun_window", positive("s"), "the window of max_overruns",
            [](S & x) -> auto& { return x.overrun_window; });
      });
  r.table<engine::RealTimeConfig>(
      "realtime", "the loop thread's real-time settings",
      [](HW & h) -> auto& { return h.dyad.realtime; },
      [](Reg<engine::RealTimeConfig>& s) {
        using R = engine::RealTimeConfig;
        s.number(
            "priority", integer("", 0, 99), "SCHED_FIFO priority (0: do not ask)",
            [](R & x) -> auto& { return x.priority; });
        s.boolean(
            "lock_memory", "mlockall at start", [](R & x) -> auto& { return x.lock_memory; });
        s.number(
            "pdo_wait_fraction", {.min = 0, .max = 1, .min_exclusive = true, .max_exclusive = true},
            "how long a tick waits for its PDOs, of the period",
            [](R & x) -> auto& { return x.pdo_wait_fraction; });
      });
  for (int i = 0; i < engine::kExos; ++i) {
    const std::string key = i == 0 ? "A" : "B";
    r.table<ExoConfig>(
        key,
        i == 0 ? "user A's exoskeleton: the keys below"
               : "user B's exoskeleton: the same keys as A",
        [i](HW & h) -> auto& { return h.dyad.exo[i]; }, x2, i == 0);
  }
  r.table<backends::SimulatorSettings>(
      "simulator", "the built-in simulated dyad (simulated = true)",
      [](HW & h) -> auto& { return h.simulator; },
      [](Reg<backends::SimulatorSettings>& s) {
        using S = backends::SimulatorSettings;
        s.number(
            "seed", integer("", 0, 9007199254740992.0),
            "all of the simulator's randomness: same seed, same session",
            [](S & x) -> auto& { return x.seed; });
        s.boolean(
            "stand_during_startup", "the users stand while the strain gauges are zeroed",
            [](S & x) -> auto& { return x.stand_during_startup; });
        for (int i = 0; i < engine::kExos; ++i) {
          const std::string key = i == 0 ? "A" : "B";
          s.table<sim::SimulatedExoConfig>(
              key,
              i == 0 ? "user A and his exo's plant: the keys below"
                     : "user B and his plant: the same keys as simulator.A",
              [i](S & x) -> auto& { return x.plant[i]; },
              [i](Reg<sim::SimulatedExoConfig>& p) { plant(p, i); }, i == 0);
          s.probe(key + ".user (profile)", [i](const S& x) { return profile_text(x.users[i]); });
        }
      });
  reg.schema = std::move(r.schema);
  return reg;
}

}  // namespace

const Registry& registry() {
  static const Registry r = build();
  return r;
}

}  // namespace exodyad::script::hwkeys
