#include "sim/simulated_exo.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace exodyad::sim {
namespace {

using model::Body;
using model::Leg;
using model::Support;

// Seeds of the independent random streams of one exo.
constexpr std::uint64_t kWalkerStream = 0x57a1c3e5ULL;
constexpr std::uint64_t kSensorStream = 0x5e9502d1ULL;

void require(bool ok, const char* field, const std::string& what) {
  if (!ok) throw std::invalid_argument(std::string("simulated exo config: ") + field + " " + what);
}

model::SegmentInertia scaled(model::SegmentInertia s, double factor) {
  s.mass *= factor;
  s.inertia_com *= factor;
  return s;
}

}  // namespace

void SimulatedExoConfig::validate() const {
  require(exo_mass_scale > 0 && exo_mass_scale <= 10, "exo_mass_scale", "must be in (0, 10]");
  require((rotor_inertia.array() >= 0).all() && rotor_inertia.allFinite(), "rotor_inertia",
          "must be finite and >= 0");
  require((friction.viscous.array() >= 0).all() && friction.viscous.allFinite(), "friction.viscous",
          "must be finite and >= 0");
  require((friction.coulomb.array() >= 0).all() && friction.coulomb.allFinite(), "friction.coulomb",
          "must be finite and >= 0");
  require(friction.smoothing_velocity > 0, "friction.smoothing_velocity", "must be > 0 rad/s");
  require((motor_torque_max.array() > 0).all() && motor_torque_max.allFinite(), "motor_torque_max",
          "must be finite and > 0");
  require((stop_min.array() < stop_max.array()).all(), "stop_min", "must be below stop_max");
  require(stop_stiffness >= 0 && stop_damping >= 0, "stop_stiffness",
          "and stop_damping must be >= 0");
  require(belt_speed >= 0 && belt_speed < 5, "belt_speed", "must be in [0, 5) m/s");
  require(control_period > 0 && control_period <= 0.1, "control_period", "must be in (0, 0.1] s");
  require(substeps >= 1 && substeps <= 100, "substeps", "must be in 1..100");
  require(initial_phase >= 0 && initial_phase < 1, "initial_phase", "must be in [0, 1)");
  sensors.validate();
}

SimulatedExo::SimulatedExo(const SimulatedExoConfig& config, const UserProfile& user)
    : config_(config), sensor_model_(config.sensors, config.seed ^ kSensorStream) {
  config_.validate();
  user.validate();

  // The plant's exo alone: its own parameters, optionally with all masses scaled.
  model::ModelParameters exo = config_.exo;
  exo.backpack_payload = exo.thigh_payload = exo.shank_payload = model::SegmentInertia{};
  exo.rotor_inertia = config_.rotor_inertia;
  if (config_.exo_mass_scale != 1.0) {
    const auto base = model::ExoModel::load(config_.urdf, exo);
    exo.backpack = scaled(base->body(Body::Backpack), config_.exo_mass_scale);
    exo.thigh = scaled(base->body(Body::LeftThigh), config_.exo_mass_scale);
    exo.shank = scaled(base->body(Body::LeftShank), config_.exo_mass_scale);
  }
  exo_ = model::ExoModel::load(config_.urdf, exo);
  exo.thigh_length = exo_->thigh_length();
  exo.shank_length = exo_->shank_length();

  // The user's segments, on the exo's links.
  const BodySegments seg = body_segments(user, exo_->thigh_length(), exo_->shank_length());
  model::ModelParameters plant = exo;
  plant.backpack_payload = seg.trunk;
  plant.thigh_payload = seg.thigh;
  plant.shank_payload = seg.shank;
  plant_ = model::ExoModel::load(config_.urdf, plant);
  model::ModelParameters body;
  body.thigh_length = exo.thigh_length;
  body.shank_length = exo.shank_length;
  body.backpack = seg.trunk;
  body.thigh = seg.thigh;
  body.shank = seg.shank;
  body_ = model::ExoModel::load(config_.urdf, body);

  exo_data_ = std::make_unique<model::ModelData>(*exo_);
  plant_data_ = std::make_unique<model::ModelData>(*plant_);
  walker_ = std::make_unique<Walker>(user, *body_, config_.initial_phase, config_.walking,
                                     config_.seed ^ kWalkerStream);
  gravity_weight_ = plant_->total_mass() * model::kGravity;

  // Start on the pattern (or standing), at rest in the treadmill frame's origin.
  walker_->reference(q_, qd_);
  last_strike_ = config_.initial_phase < 0.5 ? Leg::Left : Leg::Right;
  publish();
}

SimulatedExo::~SimulatedExo() = default;

void SimulatedExo::impose_backpack_pitch(double pitch) {
  if (!std::isfinite(pitch)) throw std::invalid_argument("impose_backpack_pitch: pitch not finite");
  imposed_pitch_ = pitch;
  imposed_pitch_active_ = true;
}

void SimulatedExo::step(const Vec4& command) {
  Vec4 u;
  truth_.motor_saturated = 0;
  for (int j = 0; j < 4; ++j) {
    const double m = config_.motor_torque_max[j];
    const double c = std::isfinite(command[j]) ? command[j] : 0.0;
    u[j] = std::clamp(c, -m, m);
    if (u[j] != command[j]) truth_.motor_saturated |= static_cast<std::uint8_t>(1u << j);
  }
  visual_mailbox_.deliver_to(*walker_);
  const double dt = config_.control_period;
  walker_->begin_period(-truth_.tau_int.tail<4>(), dt);
  truth_.heel_strike = false;

  // M, C qd and g once per period (the stiff forces are re-evaluated every substep), for the
  // plant and, at the same state, for the exo alone (the true interaction torque).
  const double alpha = walker_->stance_factor();
  model::compute_blended_dynamics(*plant_, *plant_data_, alpha, q_, qd_, dyn_);
  model::compute_blended_dynamics(*exo_, *exo_data_, alpha, q_, qd_, dyn_exo_);
  const double h = dt / config_.substeps;
  for (int s = 0; s < config_.substeps; ++s) substep(h, u);
  truth_.tau_int.noalias() = dyn_exo_.M * truth_.qdd;
  truth_.tau_int += dyn_exo_.Cqd + dyn_exo_.g;
  truth_.tau_int.tail<4>() -= truth_.tau_strain;

  truth_.tau_motor = u;
  publish();
}

void SimulatedExo::publish() {
  truth_.time = time_;
  truth_.q = q_;
  truth_.qd = qd_;
  truth_.stance_factor = walker_->stance_factor();
  truth_.support = walker_->support();
  truth_.phase = walker_->phase();
  truth_.phase_rate = walker_->phase_rate();
  truth_.stance_ankle_x = stance_ankle_x_;
  walker_->reference(truth_.q_ref, truth_.qd_ref);
  truth_.foot_load = {truth_.stance_factor * gravity_weight_,
                      (1 - truth_.stance_factor) * gravity_weight_};
  SensedTruth sensed;
  sensed.time = time_;
  sensed.q = q_;
  sensed.qd = qd_;
  sensed.tau_motor = truth_.tau_motor;
  sensed.tau_strain = truth_.tau_strain;
  sensed.foot_load = truth_.foot_load;
  sensor_model_.sample(sensed, sensors_);
}

void SimulatedExo::substep(double h, const Vec4& u) {
  // Forces at the start of the substep and their local stiffness K and damping D.
  Vec5 force = Vec5::Zero();
  model::Mat5 stiffness = model::Mat5::Zero(), damping = model::Mat5::Zero();
  const FrictionModel& fr = config_.friction;
  Vec4 friction, friction_slope;
  for (int j = 0; j < 4; ++j) {
    const double v = qd_[j + 1];
    const double t = std::tanh(v / fr.smoothing_velocity);
    friction[j] = fr.viscous[j] * v + fr.coulomb[j] * t;
    friction_slope[j] = fr.viscous[j] + fr.coulomb[j] * (1 - t * t) / fr.smoothing_velocity;
  }
  HumanTorques human;
  walker_->torques(q_, qd_, dyn_.g[0], human);
  if (!config_.user_active) human = HumanTorques{};
  force = human.force;
  force.tail<4>() += u - friction;
  force[0] += external_pitch_torque_;
  stiffness += human.stiffness;
  damping += human.damping;
  damping.diagonal().tail<4>() += friction_slope;
  Vec4 stop = Vec4::Zero(), stop_k = Vec4::Zero(), stop_d = Vec4::Zero();
  for (int j = 0; j < 4; ++j) {
    const double q = q_[j + 1], qd = qd_[j + 1];
    const double lo = config_.stop_min[j], hi = config_.stop_max[j];
    if (q < lo || q > hi) {
      stop[j] = config_.stop_stiffness * ((q < lo ? lo : hi) - q) - config_.stop_damping * qd;
      stop_k[j] = config_.stop_stiffness;
      stop_d[j] = config_.stop_damping;
    }
  }
  force.tail<4>() += stop;
  stiffness.diagonal().tail<4>() += stop_k;
  damping.diagonal().tail<4>() += stop_d;
  if (imposed_pitch_active_) {
    // Someone holding the backpack: stiff enough to win against the user's balance.
    constexpr double kStiffness = 20000.0, kDamping = 2000.0;
    force[0] += kStiffness * (imposed_pitch_ - q_[0]) - kDamping * qd_[0];
    stiffness(0, 0) += kStiffness;
    damping(0, 0) += kDamping;
  }

  model::Mat5 a = dyn_.M;
  a.diagonal().tail<4>() += config_.rotor_inertia;
  a += h * damping + h * h * stiffness;
  const Vec5 rhs = force - h * (stiffness * qd_) - dyn_.Cqd - dyn_.g;
  const Vec5 qdd = Eigen::LLT<model::Mat5>(a).solve(rhs);

  // What acted over the substep (the forces linearized at its end, as integrated).
  const Vec4 qdd_j = qdd.tail<4>();
  truth_.qdd = qdd;
  truth_.tau_friction = friction + h * friction_slope.cwiseProduct(qdd_j);
  truth_.tau_strain = u - config_.rotor_inertia.cwiseProduct(qdd_j) - truth_.tau_friction;
  truth_.tau_human =
      human.force - human.stiffness * (h * (qd_ + h * qdd)) - human.damping * (h * qdd);
  truth_.balance_saturated = human.balance_saturated;
  const Vec4 dq_end = h * (qd_.tail<4>() + h * qdd_j);
  truth_.tau_stop = stop - stop_k.cwiseProduct(dq_end) - stop_d.cwiseProduct(h * qdd_j);

  qd_ += h * qdd;
  q_ += h * qd_;
  time_ += h;
  stance_ankle_x_ -= config_.belt_speed * h;
  if (const auto leg = walker_->advance(h)) heel_strike(*leg);
}

void SimulatedExo::heel_strike(Leg leg) {
  const Support old_stance = leg == Leg::Left ? Support::RightStance : Support::LeftStance;
  heel_strike_impact(*plant_, *plant_data_, old_stance, q_, qd_, config_.rotor_inertia,
                     truth_.last_impact);
  qd_ = truth_.last_impact.qd_after;
  stance_ankle_x_ += truth_.last_impact.touchdown.x();
  last_strike_ = leg;
  truth_.heel_strike = true;
  truth_.heel_strike_leg = leg;
  truth_.heel_strike_time = time_;
  ++truth_.heel_strikes;
}

void SimulatedExo::world_joint_positions(model::JointPositions& out) {
  model::joint_positions(*plant_, *plant_data_,
                         last_strike_ == Leg::Left ? Support::LeftStance : Support::RightStance, q_,
                         out);
  const model::Vec2 origin(stance_ankle_x_, 0.0);
  out.hip += origin;
  out.knee_L += origin;
  out.knee_R += origin;
  out.ankle_L += origin;
  out.ankle_R += origin;
  out.backpack_top += origin;
}

}  // namespace exodyad::sim
