#include "sim/walker.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace exodyad::sim {
namespace {

using model::Leg;
using model::Support;

constexpr double kPi = std::numbers::pi;

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

double wrap01(double x) { return x - std::floor(x); }

// Stance-impedance weight over a leg's cycle: the knee stiffens in terminal swing before heel
// strike (pre-activation) and relaxes around toe-off.
constexpr double kPreactivation = 0.04;  // cycles before heel strike
constexpr double kToeOffBlend = 0.02;    // half width around toe-off, cycles

double stance_weight_at(double leg_phase, double stance_fraction) {
  const double x = wrap01(leg_phase);
  if (x >= 1.0 - kPreactivation) return smoothstep((x - (1.0 - kPreactivation)) / kPreactivation);
  return 1.0 - smoothstep((x - (stance_fraction - kToeOffBlend)) / (2 * kToeOffBlend));
}

// Share of the body weight on a leg: it loads during the first double stance after its heel
// strike and unloads during the double stance before its toe-off.
double load_share_at(double leg_phase, double stance_fraction) {
  const double x = wrap01(leg_phase);
  const double ds = stance_fraction - 0.5;
  if (x < ds) return smoothstep(x / ds);
  if (x < 0.5) return 1.0;
  if (x < stance_fraction) return 1.0 - smoothstep((x - 0.5) / ds);
  return 0.0;
}

}  // namespace

double lowest_ankle_height(const GaitPattern& pattern, double trunk_lean, double thigh_length,
                           double shank_length) {
  // The ankle relative to the hip, gravity-aligned (absolute thigh = hip - pitch, shank =
  // thigh - knee), over the pattern's cycle at the display's sampling.
  double lowest = 0;
  LegReference l;
  for (int i = 0; i < VisualReference::kSamples; ++i) {
    pattern.evaluate(static_cast<double>(i) / VisualReference::kSamples, l);
    const double thigh = l.q[0] - trunk_lean;
    const double y = -(thigh_length * std::cos(thigh) + shank_length * std::cos(thigh - l.q[1]));
    lowest = i == 0 ? y : std::min(lowest, y);
  }
  return lowest;
}

double stance_factor_at(double phase, double stance_fraction) {
  return load_share_at(phase, stance_fraction);
}

void gravity_and_gradient(const model::ExoModel& model, model::ModelData& data, double alpha,
                          const Vec5& q, Vec5& g, model::Mat5& gradient) {
  constexpr double kStep = 1e-6;  // rad
  model::Dynamics d;
  model::compute_blended_dynamics(model, data, alpha, q, Vec5::Zero(), d);
  g = d.g;
  for (int i = 0; i < 5; ++i) {
    Vec5 qp = q, qm = q;
    qp[i] += kStep;
    qm[i] -= kStep;
    model::compute_blended_dynamics(model, data, alpha, qp, Vec5::Zero(), d);
    const Vec5 gp = d.g;
    model::compute_blended_dynamics(model, data, alpha, qm, Vec5::Zero(), d);
    gradient.col(i) = (gp - d.g) / (2 * kStep);
  }
}

void FeedforwardTable::build(const model::ExoModel& body, model::ModelData& data,
                             const GaitPattern& left, const GaitPattern& right, double trunk_lean,
                             double stance_fraction) {
  model::Dynamics d;
  LegReference l, r;
  for (int i = 0; i <= kSamples; ++i) {
    const double phase = static_cast<double>(i) / kSamples;
    const double alpha = load_share_at(phase, stance_fraction);
    left.evaluate(phase, l);
    right.evaluate(phase - 0.5, r);
    const Vec5 q(trunk_lean, l.q[0], l.q[1], r.q[0], r.q[1]);
    const Vec5 dq(0, l.dq[0], l.dq[1], r.dq[0], r.dq[1]);
    const Vec5 ddq(0, l.ddq[0], l.ddq[1], r.ddq[0], r.ddq[1]);
    Feedforward& f = table_[i];
    model::compute_blended_dynamics(body, data, alpha, q, dq, d);
    // C(q, qd) qd is quadratic in qd: with qd = dq/dphase * rate, both terms scale with rate^2.
    f.inertial.noalias() = d.M * ddq;
    f.inertial += d.Cqd;
    gravity_and_gradient(body, data, alpha, q, f.gravity, f.gravity_gradient);
  }
}

void FeedforwardTable::lookup(double phase, Feedforward& out) const {
  const double x = wrap01(phase) * kSamples;
  const int i = std::clamp(static_cast<int>(x), 0, kSamples - 1);
  const double t = x - i;
  const Feedforward& a = table_[i];
  const Feedforward& b = table_[i + 1];
  out.inertial = (1 - t) * a.inertial + t * b.inertial;
  out.gravity = (1 - t) * a.gravity + t * b.gravity;
  out.gravity_gradient = (1 - t) * a.gravity_gradient + t * b.gravity_gradient;
}

Walker::Walker(const UserProfile& user, const model::ExoModel& body, double initial_phase,
               bool walking, std::uint64_t seed)
    : user_(user),
      body_(body),
      data_(std::make_unique<model::ModelData>(body)),
      rng_(seed),
      walking_(walking),
      onset_(walking ? 1.0 : 0.0) {
  user_.validate();
  if (!(initial_phase >= 0 && initial_phase < 1)) {
    std::ostringstream msg;
    msg << "walker '" << user_.name << "': initial_phase must be in [0, 1) (got " << initial_phase
        << ")";
    throw std::invalid_argument(msg.str());
  }
  phase_ = initial_phase;
  learned_.fill(Vec4::Zero());
  pattern_ = gait_pattern(user_);
  visual_pattern_ = pattern_;
  own_table_.build(body_, *data_, pattern_, pattern_, user_.trunk_lean, user_.stance_fraction);
  // Standing: upright, knees slightly flexed (off the X2's knee stop).
  standing_q_ << user_.trunk_lean, 0.0, 0.05, 0.0, 0.05;
  gravity_and_gradient(body_, *data_, 0.5, standing_q_, standing_.gravity,
                       standing_.gravity_gradient);
  LegReference l;
  double sum = 0;
  constexpr int kSamples = 200;
  for (int i = 0; i < kSamples; ++i) {
    pattern_.evaluate(static_cast<double>(i) / kSamples, l);
    sum += 2.0 * l.dq.squaredNorm();  // both legs: the same curve half a cycle apart
  }
  mean_pattern_speed2_ = sum / kSamples;
  omega_ = 1.0 / user_.stride_time;
  phase_rate_ = onset_ * omega_;
}

Walker::~Walker() = default;

double Walker::stance_factor() const {
  const double beta = smoothstep(onset_);
  return (1 - beta) * 0.5 + beta * load_share_at(phase_, user_.stance_fraction);
}

Support Walker::support() const {
  return stance_factor() >= 0.5 ? Support::LeftStance : Support::RightStance;
}

void Walker::begin_period(const Vec4& felt_torque, double dt) {
  if (felt_torque.allFinite()) {
    const double a = 1.0 - std::exp(-2.0 * kPi * user_.felt_torque_cutoff * dt);
    felt_ += a * (felt_torque - felt_);
  }
  // Ornstein-Uhlenbeck processes: stride-time variability (correlated over about a stride) and
  // motor noise (over motor_noise_time), each with the profile's stationary deviation.
  const double rho_f = std::exp(-dt / user_.stride_time);
  frequency_noise_ = rho_f * frequency_noise_ +
                     user_.stride_time_cv * std::sqrt(1 - rho_f * rho_f) * rng_.normal();
  omega_ = (1.0 + frequency_noise_) / user_.stride_time;
  const double rho_m = std::exp(-dt / user_.motor_noise_time);
  const double sigma_m = user_.motor_noise * std::sqrt(1 - rho_m * rho_m);
  for (int j = 0; j < 4; ++j) motor_noise_[j] = rho_m * motor_noise_[j] + sigma_m * rng_.normal();
  // Gait onset and stop over one stride; the visual pattern's weight first-order.
  const double step = dt / user_.stride_time;
  onset_ = walking_ ? std::min(1.0, onset_ + step) : std::max(0.0, onset_ - step);
  if (visual_dead_time_ > 0 && (visual_dead_time_ -= dt) <= 0) {
    visual_target_ = visual_pending_target_;
  }
  visual_weight_ +=
      (1.0 - std::exp(-dt / visual_time_constant_)) * (visual_target_ - visual_weight_);

  // Adaptation: average the impedance's torque over each phase bin; on leaving a bin, update its
  // learned feedforward once (once per stride).
  if (user_.adaptation_rate > 0 && onset_ >= 1.0) {
    const int bin = std::min(kAdaptationBins - 1, static_cast<int>(phase_ * kAdaptationBins));
    if (bin != feedback_bin_) {
      if (feedback_bin_ >= 0 && feedback_time_ > 0) {
        Vec4& l = learned_[feedback_bin_];
        l = user_.adaptation_retention * l +
            user_.adaptation_rate * (feedback_sum_ / feedback_time_);
      }
      feedback_bin_ = bin;
      feedback_sum_.setZero();
      feedback_time_ = 0;
    }
    feedback_sum_ += last_feedback_ * dt;
    feedback_time_ += dt;
  }
}

Vec4 Walker::learned_feedforward(double phase) const {
  // Linear between bin centres, periodic.
  const double x = wrap01(phase) * kAdaptationBins - 0.5;
  const int i = static_cast<int>(std::floor(x));
  const double t = x - i;
  const int a = (i + kAdaptationBins) % kAdaptationBins, b = (i + 1) % kAdaptationBins;
  return (1 - t) * learned_[a] + t * learned_[b];
}

void Walker::pattern_reference(double phase, const GaitPattern& left, const GaitPattern& right,
                               Vec5& q, Vec5& dq, Vec5& ddq) const {
  LegReference l, r;
  left.evaluate(phase, l);
  right.evaluate(phase - 0.5, r);
  q << user_.trunk_lean, l.q[0], l.q[1], r.q[0], r.q[1];
  dq << 0, l.dq[0], l.dq[1], r.dq[0], r.dq[1];
  ddq << 0, l.ddq[0], l.ddq[1], r.ddq[0], r.ddq[1];
}

void Walker::blended_reference(double phase, Vec5& q, Vec5& dq, Vec5& ddq) const {
  pattern_reference(phase, pattern_, pattern_, q, dq, ddq);
  if (visual_weight_ <= 0) return;
  Vec5 qv, dqv, ddqv;
  const bool left = visual_leg_ == Leg::Left;
  pattern_reference(phase, left ? visual_pattern_ : pattern_, left ? pattern_ : visual_pattern_, qv,
                    dqv, ddqv);
  const double w = visual_weight_;
  q = (1 - w) * q + w * qv;
  dq = (1 - w) * dq + w * dqv;
  ddq = (1 - w) * ddq + w * ddqv;
}

void Walker::torques(const Vec5& q, const Vec5& qd, double pitch_gravity, HumanTorques& out) {
  const double beta = smoothstep(onset_);
  Vec5 qp, dqp, ddqp;
  blended_reference(phase_, qp, dqp, ddqp);
  Feedforward ff;
  own_table_.lookup(phase_, ff);
  if (visual_weight_ > 0) {
    Feedforward fv;
    visual_table_.lookup(phase_, fv);
    const double w = visual_weight_;
    ff.inertial = (1 - w) * ff.inertial + w * fv.inertial;
    ff.gravity = (1 - w) * ff.gravity + w * fv.gravity;
    ff.gravity_gradient = (1 - w) * ff.gravity_gradient + w * fv.gravity_gradient;
  }

  // Phase rate: own frequency plus the felt torque projected on the pattern's direction.
  const double omega0 = 1.0 / user_.stride_time;
  const double push = dqp.tail<4>().dot(felt_) / mean_pattern_speed2_;
  phase_rate_ =
      beta * std::clamp(omega_ + user_.phase_sensitivity * push, 0.5 * omega0, 1.5 * omega0);

  const Vec5 q_ref = (1 - beta) * standing_q_ + beta * qp;
  const Vec5 qd_ref = beta * phase_rate_ * dqp;
  // Own weight at the actual posture, linearized about the pattern (or the standing posture).
  const Feedforward& st = standing_;
  // The gradient only where the weight bears on the support: weighted by each leg's share of
  // the load (the trunk fully), so that a swing leg keeps its pendulum dynamics (ballistic
  // swing, Mochon and McMahon 1980, J Biomech 13) while the stance leg and trunk do not fall.
  const double alpha = stance_factor();
  const Vec5 bearing(1, alpha, alpha, 1 - alpha, 1 - alpha);
  const model::Mat5 gradient = bearing.asDiagonal() *
                               (beta * ff.gravity_gradient + (1 - beta) * st.gravity_gradient) *
                               bearing.asDiagonal();
  const Vec5 own_gravity = beta * (ff.gravity + gradient * (q - qp)) +
                           (1 - beta) * (st.gravity + gradient * (q - standing_q_));
  const Vec5 feedforward =
      user_.feedforward_scale * (beta * phase_rate_ * phase_rate_ * ff.inertial + own_gravity);

  // Joint impedance toward the reference, per leg between its swing and stance values.
  Vec5 k = Vec5::Zero(), d = Vec5::Zero();
  for (int leg = 0; leg < 2; ++leg) {
    const double sigma =
        (1 - beta) + beta * stance_weight_at(phase_ - 0.5 * leg, user_.stance_fraction);
    const int hip = 1 + 2 * leg, knee = 2 + 2 * leg;
    k[hip] = user_.hip_stiffness_swing +
             sigma * (user_.hip_stiffness_stance - user_.hip_stiffness_swing);
    d[hip] = user_.hip_damping_swing + sigma * (user_.hip_damping_stance - user_.hip_damping_swing);
    k[knee] = user_.knee_stiffness_swing +
              sigma * (user_.knee_stiffness_stance - user_.knee_stiffness_swing);
    d[knee] =
        user_.knee_damping_swing + sigma * (user_.knee_damping_stance - user_.knee_damping_swing);
  }
  const Vec5 e = q_ref - q, ed = qd_ref - qd;
  last_feedback_ = k.tail<4>().cwiseProduct(e.tail<4>()) + d.tail<4>().cwiseProduct(ed.tail<4>());
  out.force.tail<4>() =
      feedforward.tail<4>() + beta * learned_feedforward(phase_) + last_feedback_ + motor_noise_;

  // Trunk balance: the weight's moment on the pitch at the actual posture, the pattern's inertial
  // feedforward and a PD toward the trunk lean, within the user's strength.
  const double balance =
      pitch_gravity + user_.feedforward_scale * beta * phase_rate_ * phase_rate_ * ff.inertial[0] +
      user_.balance_stiffness * e[0] - user_.balance_damping * qd[0];
  out.balance_saturated = std::abs(balance) > user_.balance_torque_max;
  out.force[0] = std::clamp(balance, -user_.balance_torque_max, user_.balance_torque_max);
  if (!out.balance_saturated) {
    k[0] = user_.balance_stiffness;
    d[0] = user_.balance_damping;
  }
  out.stiffness = k.asDiagonal();
  out.damping = d.asDiagonal();

  // Stance ankles, each in proportion to the weight on its foot: a leg's ankle angle (forward
  // rotation of the shank over the foot) is pitch - hip + knee of that leg, so a torque there is
  // the generalized force a * v.
  for (int leg = 0; leg < 2; ++leg) {
    const double share = leg == 0 ? alpha : 1 - alpha;
    if (share <= 0) continue;
    Vec5 v = Vec5::Zero();
    v[0] = 1;
    v[1 + 2 * leg] = -1;
    v[2 + 2 * leg] = 1;
    const double ka = share * user_.ankle_stiffness, da = share * user_.ankle_damping;
    out.force += (ka * v.dot(e) + da * v.dot(ed)) * v;
    out.stiffness += ka * v * v.transpose();
    out.damping += da * v * v.transpose();
  }
}

std::optional<Leg> Walker::advance(double h) {
  const double before = phase_;
  double after = phase_ + h * phase_rate_;
  std::optional<Leg> strike;
  if (before < 0.5 && after >= 0.5) strike = Leg::Right;
  if (after >= 1.0) {
    after -= 1.0;
    strike = Leg::Left;
  }
  phase_ = after;
  return strike;
}

void Walker::reference(Vec5& q, Vec5& qd) const {
  const double beta = smoothstep(onset_);
  Vec5 qp, dqp, ddqp;
  blended_reference(phase_, qp, dqp, ddqp);
  q = (1 - beta) * standing_q_ + beta * qp;
  qd = beta * phase_rate_ * dqp;
}

void Walker::check_visual_reference(const VisualReference& v) const {
  const auto fail = [this](const std::string& what) {
    throw std::invalid_argument("walker '" + user_.name + "': visual reference: " + what);
  };
  if (!(v.gain >= 0 && v.gain <= 1)) fail("gain must be in [0, 1]");
  if (!(v.time_constant > 0)) fail("time_constant must be > 0 s");
  if (!(v.delay >= 0 && v.delay <= 2)) fail("delay must be in [0, 2] s");
  for (int i = 0; i < VisualReference::kSamples; ++i) {
    if (!v.ankle[i].allFinite() || v.ankle[i].norm() < 1e-3) {
      fail("ankle sample " + std::to_string(i) + " is not finite or at the hip");
    }
  }
}

void Walker::set_visual_reference(const VisualReference& v) {
  check_visual_reference(v);
  const double lt = body_.thigh_length(), ls = body_.shank_length();
  // The ground (walker.hpp): the loop's lowest point goes where the user's own ankle is lowest,
  // his stance foot on the belt.
  double shown_lowest = v.ankle[0].y();
  for (const Vec2& r : v.ankle) shown_lowest = std::min(shown_lowest, r.y());
  const Vec2 lift(0, lowest_ankle_height(pattern_, user_.trunk_lean, lt, ls) - shown_lowest);
  std::array<double, VisualReference::kSamples> hip{}, knee{};
  for (int i = 0; i < VisualReference::kSamples; ++i) {
    const Vec2 r = v.ankle[i] + lift;
    // A target out of reach is tracked as closely as the leg allows (straight knee).
    const double d = std::clamp(r.norm(), std::abs(lt - ls) + 1e-6, lt + ls);
    // Two-link inverse kinematics with the knee flexed (shank behind the thigh line):
    // absolute angles from the downward vertical, thigh = hip - pitch.
    const double alpha = std::atan2(r.x(), -r.y());
    const double at_hip =
        std::acos(std::clamp((lt * lt + d * d - ls * ls) / (2 * lt * d), -1.0, 1.0));
    const double inner =
        std::acos(std::clamp((lt * lt + ls * ls - d * d) / (2 * lt * ls), -1.0, 1.0));
    hip[i] = alpha + at_hip + user_.trunk_lean;
    knee[i] = kPi - inner;
  }
  // No phase lag: the user walks the periodic path with his own phase (walker.hpp).
  const auto h = FourierSeries::fit_uniform(hip, FourierSeries::kMaxHarmonics);
  const auto k = FourierSeries::fit_uniform(knee, FourierSeries::kMaxHarmonics);
  // The path is given over the leg's own phase: no re-timing (toe-off maps to itself).
  visual_pattern_ = GaitPattern(h, k, user_.stance_fraction, user_.stance_fraction);
  visual_leg_ = v.leg;
  const bool left = v.leg == Leg::Left;
  visual_table_.build(body_, *data_, left ? visual_pattern_ : pattern_,
                      left ? pattern_ : visual_pattern_, user_.trunk_lean, user_.stance_fraction);
  visual_time_constant_ = v.time_constant;
  if (v.delay > 0) {
    visual_pending_target_ = v.gain;
    visual_dead_time_ = v.delay;
  } else {
    visual_target_ = v.gain;
    visual_dead_time_ = 0;
  }
}

}  // namespace exodyad::sim
