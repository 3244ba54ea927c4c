#include "coupling/coupling.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

// Signs (docs/architecture.md, Conventions): tau_int is the torque the user applies to the exo;
// rendering it the exo applies -tau_int to the user, so the user FEELS -tau_int.
//
// Joint space, eq. 1: the virtual spring between the users has the potential
//   V = 1/2 e^T K e,  e = q_A - q_B - q0 (actuated joints).
// A spring pulling each user toward the partner acts on A with -dV/dq_A = -K e and on B with
// -dV/dq_B = +K e. The user feels -tau_int, so tau_A = +K e = dV/dq_A and tau_B = -K e = -tau_A:
// exactly eq. 1 (plus the damper C (qd_A - qd_B)). Check by energy: the power the coupling
// delivers to the users is -(tau_A . qd_A + tau_B . qd_B) = -dV/dt - ed^T C ed <= -dV/dt, i.e. it
// only returns what the spring stored and C dissipates: passive for K, C >= 0. With the opposite
// sign the users would feel a negative spring (V unbounded below), pushing them apart. At
// q_A - q_B = q0 the spring is relaxed: A's joint rests q0 more flexed than B's.
//
// Task space, eq. 2-3: V = 1/2 e^T K e with e = r_A(q_A) - r_B(q_B) - r0, r the swing ankle
// relative to the own stance ankle. dV/dq_A = J_A^T K e and dV/dq_B = -J_B^T K e, so
// tau_A = J_A^T F_A and tau_B = J_B^T F_B = -J_B^T F_A with F_A = K e + C ed (eq. 2, 3) are the
// same construction: each user feels -F at the swing ankle, pulling it toward the partner's
// ankle (plus r0), through all five coordinates including the stance leg and the backpack.
//
// Unidirectional (paper, sec. "Unidirectional interaction"): the leader's tau is set
// to zero. B follows A: tau_B = K (q_B - q_A + q0) + C (qd_B - qd_A) = component B of eq. 1. Here
// every coupling is two channels of the same law, the channel on A rendering component A of the
// bidirectional pair and the channel on B component B; bidirectional = both with equal gains.

namespace exodyad::coupling {

namespace {

using model::Support;

// Exact at the target (so "K == 0" and "ramp done" are exact comparisons).
double move_toward(double x, double target, double max_step) {
  const double d = target - x;
  if (std::abs(d) <= max_step) return target;
  return x + (d > 0 ? max_step : -max_step);
}

// Rate-limits K and C of one set toward the target (zero when `target` is null) and its neutral
// toward the target's. A neutral whose stiffness is zero moves freely: it acts on nothing yet.
template <class V>
void ramp_set(V& K, V& C, V& x0, const V* tK, const V* tC, const V* tx0, double rk, double rc,
              double rx, double dt) {
  for (int i = 0; i < K.size(); ++i) {
    if (tx0) x0[i] = K[i] == 0 ? (*tx0)[i] : move_toward(x0[i], (*tx0)[i], rx * dt);
    K[i] = move_toward(K[i], tK ? (*tK)[i] : 0.0, rk * dt);
    C[i] = move_toward(C[i], tC ? (*tC)[i] : 0.0, rc * dt);
  }
}

template <class G>
bool nonzero(const G& g) {
  return (g.K.array() != 0).any() || (g.C.array() != 0).any();
}
bool nonzero(const Gains& g) { return nonzero(g.joint) || nonzero(g.task); }

bool same(const JointGains& a, const JointGains& b) {
  return a.K == b.K && a.C == b.C && a.q0 == b.q0;
}
bool same(const TaskGains& a, const TaskGains& b) {
  return a.K == b.K && a.C == b.C && a.r0 == b.r0;
}

// The gains the channel acting on user c (0 = A, 1 = B) should reach, or null for zero gains.
const Gains* channel_target(const CouplingSettings& s, int c) {
  if (s.space == Space::None) return nullptr;
  switch (s.direction) {
    case Direction::Bidirectional:
      return &s.gains;
    case Direction::BFollowsA:
      return c == 1 ? &s.gains : nullptr;
    case Direction::AFollowsB:
      return c == 0 ? &s.gains : nullptr;
    case Direction::Asymmetric:
      return c == 0 ? &s.gains : &s.gains_b;
  }
  return nullptr;
}

std::optional<Support> common_stance(const model::GaitState& a, const model::GaitState& b) {
  if (a.contact != b.contact) return std::nullopt;
  if (a.contact == model::Contact::LeftStance) return Support::LeftStance;
  if (a.contact == model::Contact::RightStance) return Support::RightStance;
  return std::nullopt;
}

bool finite(const CouplingInput& in) {
  if (!in.q.allFinite() || !in.qd.allFinite()) return false;
  return !in.swing_valid ||
         (in.swing.r.allFinite() && in.swing.rd.allFinite() && in.swing.J.allFinite());
}

Vec5 embed(const Vec4& joints) {  // S^T: the backpack entry is 0
  Vec5 v;
  v << 0, joints;
  return v;
}

// Damping the passivity controller adds so that it dissipates `deficit` (J) within one tick at
// the current relative speed (Hannaford and Ryu 2002, variable damper), at most `max`.
double pc_damping(double deficit, double speed2, double dt, double max) {
  if (speed2 <= 1e-12) return max;
  return std::min(max, deficit / (dt * speed2));
}

}  // namespace

Coupling::Coupling(const CouplingLimits& limits) : limits_(limits) {
  if (auto why = validate(limits_)) throw std::invalid_argument("coupling: " + *why);
  reset();
}

void Coupling::set_target(const CouplingSettings& settings) {
  if (auto why = validate(settings, limits_)) throw std::invalid_argument("coupling: " + *why);
  set_validated_target(settings);
}

void Coupling::set_validated_target(const CouplingSettings& settings) {
  target_ = settings;
  for (Channel& ch : ch_) ch.tank = std::min(ch.tank, target_.tank.capacity);
}

void Coupling::reset() {
  for (Channel& ch : ch_) {
    ch = Channel{};
    ch.tank = target_.tank.initial;
  }
  fade_ = 0;
  fade_stance_ = Support::LeftStance;
  have_prev_ = false;
  for (int u = 0; u < 2; ++u) {
    prev_tau_[u].setZero();
    delivered_[u] = 0;
  }
}

std::optional<model::Support> Coupling::task_stance(const model::GaitState& a,
                                                    const model::GaitState& b) const {
  const bool in_use =
      target_.space == Space::Task || nonzero(ch_[0].applied.task) || nonzero(ch_[1].applied.task);
  if (!in_use) return std::nullopt;
  if (fade_ > 0) return fade_stance_;
  return common_stance(a, b);
}

bool Coupling::advance_ramps(double dt) {
  bool joint_on = false, task_on = false;
  for (const Channel& ch : ch_) {
    joint_on = joint_on || nonzero(ch.applied.joint);
    task_on = task_on || nonzero(ch.applied.task);
  }
  // A change of space ramps the old coupling out to zero gains before the new one comes in.
  const bool joint_may = target_.space == Space::Joint && !task_on;
  const bool task_may = target_.space == Space::Task && !joint_on;
  const RampRates& r = target_.ramp;
  bool ramping = false;
  for (int c = 0; c < 2; ++c) {
    if (!nonzero(ch_[c].applied)) {
      // Zero gains store no energy: the observer and the tank start afresh when the channel
      // comes in (with the target's tank).
      ch_[c].observed = 0;
      ch_[c].tank = target_.tank.initial;
    }
    const Gains* g = channel_target(target_, c);
    JointGains& j = ch_[c].applied.joint;
    TaskGains& t = ch_[c].applied.task;
    const JointGains* tj = g && joint_may ? &g->joint : nullptr;
    const TaskGains* tt = g && task_may ? &g->task : nullptr;
    ramp_set(j.K, j.C, j.q0, tj ? &tj->K : nullptr, tj ? &tj->C : nullptr, tj ? &tj->q0 : nullptr,
             r.joint_k, r.joint_c, r.joint_q0, dt);
    ramp_set(t.K, t.C, t.r0, tt ? &tt->K : nullptr, tt ? &tt->C : nullptr, tt ? &tt->r0 : nullptr,
             r.task_k, r.task_c, r.task_r0, dt);
    // Still moving: toward the final target (the held-back new space counts as not there yet).
    const bool joint_final = g && target_.space == Space::Joint;
    const bool task_final = g && target_.space == Space::Task;
    ramping = ramping || (joint_final ? !same(j, g->joint) : nonzero(j)) ||
              (task_final ? !same(t, g->task) : nonzero(t));
  }
  return ramping;
}

void Coupling::update_fade(const CouplingInput& a, const CouplingInput& b, double dt,
                           bool& kinematics_ok) {
  const std::optional<Support> common = common_stance(a.gait, b.gait);
  // The fade belongs to one stance: a new stance is taken only once the old one faded out, so a
  // fade never mixes forces computed relative to different stance ankles.
  if (fade_ == 0 && common) fade_stance_ = *common;
  const auto ok = [&](const CouplingInput& in) {
    return in.swing_valid && in.swing_stance == fade_stance_;
  };
  kinematics_ok = ok(a) && ok(b);
  const bool engage = common && *common == fade_stance_ && kinematics_ok;
  const double goal = engage ? 1.0 : 0.0;
  const double T = target_.task_fade_time;
  fade_ = T > 0 ? move_toward(fade_, goal, dt / T) : goal;
}

void Coupling::account_energy(const CouplingInput& a, const CouplingInput& b) {
  // The torques of the last tick were held over the interval (zero-order hold), so
  // tau . (q(n) - q(n-1)) is the exact work they did: energy absorbed by the coupling.
  const Vec5 dq[2] = {a.q - prev_q_[0], b.q - prev_q_[1]};
  for (Channel& ch : ch_) {
    const double passive = ch.passive.t[0].dot(dq[0]) + ch.passive.t[1].dot(dq[1]);
    const double active = ch.active.t[0].dot(dq[0]) + ch.active.t[1].dot(dq[1]);
    ch.observed += passive;
    // The tank holds what the channel as a whole absorbed (so the passive damping refills it,
    // Franken et al. 2011), up to the capacity: the channel's net injection stays below the
    // initial level plus what its positive springs hold.
    ch.tank = std::min(target_.tank.capacity, ch.tank + passive + active);
  }
  for (int u = 0; u < 2; ++u) delivered_[u] -= prev_tau_[u].dot(dq[u]);
}

void Coupling::compute_channel(int c, const CouplingInput& a, const CouplingInput& b,
                               bool kinematics_ok, double dt) {
  Channel& ch = ch_[c];
  const JointGains& jg = ch.applied.joint;
  const TaskGains& tg = ch.applied.task;
  const PassivitySettings& ps = target_.passivity;

  // Joint space, eq. 1, in relative coordinates of the actuated joints.
  const Vec4 d = a.q.tail<4>() - b.q.tail<4>();
  const Vec4 dd = a.qd.tail<4>() - b.qd.tail<4>();
  const bool joint_active = nonzero(jg);
  // Task space, eq. 2.
  const bool task_live = nonzero(tg) && fade_ > 0 && kinematics_ok;
  Vec2 e = Vec2::Zero(), ed = Vec2::Zero();
  if (task_live) {
    e = a.swing.r - b.swing.r - tg.r0;
    ed = a.swing.rd - b.swing.rd;
  }

  // The coordinates this channel couples (nonzero K or C): the only ones the passivity
  // controller may damp.
  const Vec4 jmask = ((jg.K.array() != 0) || (jg.C.array() != 0)).cast<double>();
  const Vec2 tmask = ((tg.K.array() != 0) || (tg.C.array() != 0)).cast<double>();

  // The channel's pair with `dj`, `dtask` of added (passivity-controller) damping.
  Pair passive, active;
  const auto build = [&](double dj, double dtask) {
    passive = active = Pair{};
    if (joint_active) {
      const Vec4 ej = d - jg.q0;
      const Vec4 c = jg.C + dj * jmask;
      const Vec5 fp = embed(jg.K.cwiseMax(0.0).cwiseProduct(ej) + c.cwiseProduct(dd));
      const Vec5 fa = embed(jg.K.cwiseMin(0.0).cwiseProduct(ej));
      passive.t[0] += fp;
      passive.t[1] -= fp;
      active.t[0] += fa;
      active.t[1] -= fa;
    }
    if (task_live) {
      const Vec2 c = tg.C + dtask * tmask;
      const Vec2 fp = tg.K.cwiseMax(0.0).cwiseProduct(e) + c.cwiseProduct(ed);
      const Vec2 fa = tg.K.cwiseMin(0.0).cwiseProduct(e);
      // eq. 3: tau_A = J_A^T F, tau_B = -J_B^T F, at full fade (kept for a fade-out without
      // kinematics), then faded.
      ch.task_hold_p.t[0] = a.swing.J.transpose() * fp;
      ch.task_hold_p.t[1] = -(b.swing.J.transpose() * fp);
      ch.task_hold_a.t[0] = a.swing.J.transpose() * fa;
      ch.task_hold_a.t[1] = -(b.swing.J.transpose() * fa);
    }
    if (nonzero(tg) && fade_ > 0) {
      // Live or, if the kinematics went missing mid-fade, the last live pair fading out.
      for (int u = 0; u < 2; ++u) {
        passive.t[u] += fade_ * ch.task_hold_p.t[u];
        active.t[u] += fade_ * ch.task_hold_a.t[u];
      }
    }
  };
  build(0, 0);

  // Passivity controller (Hannaford and Ryu 2002): the observed energy including the coming
  // tick's (predicted at the current velocities, so the controller acts in the tick that would
  // cross, not one later); when it would fall below -threshold, a variable damper on the relative
  // motion of the coupled coordinates dissipates the excess within the tick.
  ch.damping_joint = ch.damping_task = 0;
  const double predicted = ch.observed + dt * (passive.t[0].dot(a.qd) + passive.t[1].dot(b.qd));
  const double deficit = -(ps.threshold + predicted);
  if (ps.enabled && deficit > 0) {
    if (joint_active) {
      ch.damping_joint =
          pc_damping(deficit, dd.cwiseProduct(jmask).squaredNorm(), dt, ps.max_damping_joint);
    } else if (task_live) {
      ch.damping_task = pc_damping(deficit, fade_ * ed.cwiseProduct(tmask).squaredNorm(), dt,
                                   ps.max_damping_task);
    }
    if (ch.damping_joint > 0 || ch.damping_task > 0) build(ch.damping_joint, ch.damping_task);
  }

  // Energy tank: the active part fades out as the tank empties, over the lowest tenth of its
  // capacity (at most 0.1 J), whichever way the power flows. A scale depending on the power's
  // sign would chatter at the boundary (ZOH: the held torque of an absorbing tick injects once
  // the motion reverses) and leak the tank empty.
  const double band = std::clamp(0.1 * target_.tank.capacity, 1e-6, 0.1);
  const bool has_active = (jg.K.array() < 0).any() || (tg.K.array() < 0).any();
  ch.active_scale = has_active ? std::clamp(ch.tank / band, 0.0, 1.0) : 1.0;
  for (Vec5& t : active.t) t *= ch.active_scale;
  ch.passive = passive;
  ch.active = active;
}

void Coupling::render(int u, const Vec5& raw, double dt, Vec5& tau, ChannelReport& report) {
  const Vec5& limit = u == 0 ? limits_.torque_limit_a : limits_.torque_limit_b;
  const double step = target_.max_torque_rate * dt;
  report.saturated = report.rate_limited = 0;
  for (int i = 0; i < 5; ++i) {
    const double prev = prev_tau_[u][i];
    double v = move_toward(prev, raw[i], step);
    if (v != raw[i]) report.rate_limited |= static_cast<std::uint8_t>(1u << i);
    // prev lies within the limits, so clamping never undoes the per-tick bound.
    if (std::abs(v) > limit[i]) {
      v = std::copysign(limit[i], v);
      report.saturated |= static_cast<std::uint8_t>(1u << i);
    }
    tau[i] = v;
  }
  prev_tau_[u] = tau;
}

void Coupling::step(const CouplingInput& a, const CouplingInput& b, double dt,
                    CouplingOutput& out) {
  // A clock that did not advance gives no time to ramp or rate-limit by: the torques hold.
  const bool dt_valid = dt > 0 && std::isfinite(dt);
  if (!dt_valid) dt = 0;
  out.input_fault = !dt_valid || !finite(a) || !finite(b);
  if (!out.input_fault && have_prev_) account_energy(a, b);
  out.ramping = advance_ramps(dt);

  Vec5 raw[2] = {Vec5::Zero(), Vec5::Zero()};
  if (out.input_fault) {
    // Nothing to compute from: ramp both torques toward zero, restart the energy accounting.
    for (Channel& ch : ch_) ch.passive = ch.active = Pair{};
    have_prev_ = false;
    fade_ = 0;
  } else {
    bool kinematics_ok = false;
    update_fade(a, b, dt, kinematics_ok);
    for (int c = 0; c < 2; ++c) compute_channel(c, a, b, kinematics_ok, dt);
    // The channel on user u renders component u of its pair.
    for (int u = 0; u < 2; ++u) raw[u] = ch_[u].passive.t[u] + ch_[u].active.t[u];
    prev_q_[0] = a.q;
    prev_q_[1] = b.q;
    have_prev_ = true;
  }
  out.ramping = out.ramping || (fade_ > 0 && fade_ < 1);

  Vec5* tau[2] = {&out.tau_a, &out.tau_b};
  for (int u = 0; u < 2; ++u) {
    render(u, raw[u], dt, *tau[u], out.channel[u]);
    const Channel& ch = ch_[u];
    ChannelReport& rep = out.channel[u];
    rep.applied = ch.applied;
    rep.observed_energy = ch.observed;
    rep.damping_joint = ch.damping_joint;
    rep.damping_task = ch.damping_task;
    rep.tank_level = ch.tank;
    rep.active_scale = ch.active_scale;
    rep.delivered_energy = delivered_[u];
  }
  out.task_fade = fade_;
  out.task_stance = fade_stance_;
}

}  // namespace exodyad::coupling
