#pragma once
// WECC: whole-exoskeleton closed-loop compensation (Kucuktabak et al. 2023, used by the ICORR 2023
// paper), the per-exo controller that renders a desired interaction torque. Pure computation:
// config + preallocated workspace, step() writes into an output, no clock, no I/O, no allocation
// per tick with the active-set solver.
//
// The problem, per tick (q, qd, the estimated tau_int and the model's M, Cqd, g at this tick):
//
// Dynamics. Link side (what the strain gauges see): M qdd + Cqd + g = S' tau_joint + tau_int,
// S = [0 | I4]. Drive side: tau_motor = tau_joint + J_r .* qdd_joint + friction.
// Eliminating tau_joint: (M + S' J_r S) qdd + Cqd + g = S' (tau_motor - friction) + tau_int.
// The decision variable is u = tau_motor - f_ff, the motor torque without the friction
// feed-forward f_ff (computed outside the optimization). If f_ff matches the friction, the
// predicted acceleration is affine in u:
//     qdd(u) = Mb^{-1} (S' u + tau_int - Cqd - g) = A u + b,   Mb = M + S' J_r S.
// (Improvement over "choose tau_joint": with u as the variable, the limits on the total motor
// command - torque, rate, power - are all boxes on u, and the rotor inertia, 1.9 kg m^2 per joint
// on the X2 and so larger than the leg's own, is in the prediction.)
//
// Virtual model control. The exo should behave as a virtual mass Mv = diag(virtual_mass) under
// the torque error: Mv qdd = tau_int - tau_int_des (if the user pushes more than desired, the exo
// yields in that direction, as a mass Mv would; with tau_int = tau_int_des it holds its velocity).
// Two ways to ask the QP for it:
//   absolute (the paper's form):  qdd_des = Mv^-1 (tau_int - tau_int_des);
//   incremental (the default):    qdd_des = qdd + (1 + beta) Mb^-1 (tau_int - tau_int_des - Mv
//   qdd),
// qdd the estimated acceleration. Both have Mv qdd = tau_int - tau_int_des as their fixed point;
// they differ in the loop through the wearer. Unconstrained, the QP makes S'u = Mb qdd_des + Cqd +
// g - tau_int, and the estimates describe the last tick (tau_int = the wearer's torque then).
// Model the wearer as his body's inertia Mu with muscles: tau_int = tau_h - Mu qdd, and the exo
// as Mb qdd = S'u - Cqd - g + tau_int. Per tick, the acceleration then obeys
//   absolute:    (Mb + Mu) qdd_k = -(Mb Mv^-1 - I) Mu qdd_{k-1} + ...,
//   incremental: (Mb + Mu) qdd_k = (Mb - (1 + beta) Mv - beta Mu) qdd_{k-1} + ...
// The absolute form's pole is -(Mb/Mv - 1) Mu/(Mb + Mu): with the X2's Mb (3.5 kg m^2 at a swing
// hip with its 1.9 kg m^2 rotor, 12 at a stance hip) and Mv = 0.3, a leg or a trunk inside the
// exo puts it far outside the unit circle; the loop only stayed bounded by limit-cycling on the
// torque-rate limit (measured in the simulated walk: the rate bound active on 60 % of the ticks,
// 20-25 Nm RMS of interaction torque). A smaller gain needs Mv > Mb/2: little transparency. The
// incremental form's pole lies between -beta and 1 - (1 + beta) Mv/Mb for any wearer inertia Mu >=
// 0, so beta < 1 keeps it inside (eigenvalues of the 5x5 generalized problem likewise); the exo's
// own inertia is compensated by the measured acceleration (as a feed-forward, Mb qdd), and beta
// feeds back the torque error that model errors and friction leave. A massless, stiff "wearer" (a
// rig) is its weak case: with the loop's delay T the exo then needs damping D > T K
// (Mb/((1+beta)Mv) - 1) from the rig; any human limb's inertia relaxes that. Noise: the command
// carries Mb times the acceleration estimate's noise (the absolute form: Mb/Mv times the
// interaction estimate's, M qdd: ~40x more at a stance hip), hence the Kalman filter and the
// pitch's acceleration from its own equation of motion in StateEstimator.
//
// Objective: min_u 1/2 e' W e + 1/2 lambda |u - u_prev|^2, W = diag(tracking_weight) >= 0, with
// the tracking error e weighted either
//   in generalized forces (default): e = Mb (A u + b - qdd_des) = S'u - (Mb qdd_des + Cqd + g -
//     tau_int), the torque by which the command misses the VMC's target: what the wearer feels
//     and the strain gauges measure. Its pitch row does not depend on u (the pitch is
//     unactuated), so the objective is W_j (u_j - r_j)^2 over the joints: the unavoidable pitch
//     share (in stance the exo is an inverted pendulum on an unactuated point foot) is left to
//     the wearer's trunk, not spread into the joints;
//   or in accelerations (the first form): e = A u + b - qdd_des. Matching joint accelerations
//     when the pitch row cannot be met moves the pitch's residual into the joint torques (in the
//     simulated stance, 20-30 Nm at the stance hip).
// lambda > 0 makes the QP strictly convex and damps torque changes in directions the weights
// leave free. Hessian A'QA + lambda I, gradient A'Q(b - qdd_des) - lambda u_prev, Q = Mb W Mb or W.
//
// Limits per joint j (all on the total command tau_motor = u + f_ff):
//   torque |tau_motor_j| <= torque_max_j and power |tau_motor_j qd_j| <= power_max_j: one box
//     |u_j + f_ff_j| <= m_j, m_j = min(torque_max_j, power_max_j / |qd_j|) (the box is shifted by
//     the friction feed-forward so that the bound holds for the total);
//   rate |tau_motor_j - tau_motor_prev_j| <= torque_rate_max_j dt: a second box, intersected with
//     the first (if they do not meet, the torque box wins and u_j is pinned to its nearest edge);
//   velocity |qd_j + qdd_j dt| <= velocity_max_j and range q_min_j <= q_j + qd_j T + qdd_j T^2/2
//     <= q_max_j (T = range_horizon, default dt): both bound the same qdd_j = (A u + b)_j, so they
//     make one two-sided row per joint (intersected intervals). A joint already beyond its range
//     is asked not to go further (q_j + ... <= q_j) rather than to be back within one tick, so
//     that a straight knee read at -0.1 deg does not command a full-torque flexion.
// That is a strictly convex QP in 4 variables with 4 boxes and 4 two-sided rows, solved exactly
// (active-set) or by Ipopt. When the motion rows cannot be met within the torque box (e.g. too
// fast toward the end of the range to stop in time), PrioritizedQp gives the defined answer: the
// torque box holds, the motion limits are violated as little as possible (in rad/s^2, up to a
// 1e-3 weight on the objective; with the torque metric 1 rad/s^2 beyond a limit weighs as much
// as 32 Nm of torque error, 3-10 rad/s^2 of it at the X2's joints), and the output says so
// (feasible = false, the violation per joint).
// A failed solve or non-finite input: the previous command clamped into this tick's box, flagged.

#include <array>
#include <cstdint>
#include <memory>

#include "control/exo_state.hpp"
#include "control/friction.hpp"
#include "control/ipopt_solver.hpp"
#include "control/prioritized_qp.hpp"
#include "control/qp.hpp"

namespace exodyad::control {

// The defaults are the hardware description's (hw/*.lua) defaults; each with its reason.
struct JointLimits {
  // torque_max 70 Nm: CORC's code default for the X2, 30 % under the drives' configured 100 Nm
  // trip (docs/hardware.md, Limits), so that the command never trips a drive; above the rated 39 Nm
  // continuous, which walking exceeds only in short peaks (the stance hip at heel strike).
  Vec4 torque_max = Vec4::Constant(70.0);  // Nm
  // torque_rate_max 4000 Nm/s (12 Nm per 3 ms tick): ours, a bound on what a wrong estimate can
  // do within one tick; walking through WECC needs ~2.5 Nm per tick RMS, with the noise.
  Vec4 torque_rate_max = Vec4::Constant(4000.0);  // Nm/s
  // power_max 95 W: CORC's configuration (commented out there). It binds in terminal swing, when
  // the knee's rotor (1.9 kg m^2) would need ~200 W to follow the wearer's fast extension: the
  // wearer then moves part of the rotor himself (the knee's interaction torque peaks there).
  Vec4 power_max = Vec4::Constant(95.0);  // W
  // velocity_max 4.5 rad/s: the drives' configured trip (CORC's x2 configuration; 3.0 is its code
  // default). The velocity row keeps WECC from driving a joint past it; a bound below the trip
  // would brake the wearer's own knee extension at heel strike (the simulated user A alone reaches
  // 5 rad/s), at 3.0 rad/s 640-1650 of 20,000 ticks of the simulated walk were infeasible.
  Vec4 velocity_max = Vec4::Constant(4.5);  // rad/s
  // The X2's ranges (docs/hardware.md, Limits): hip -40..120 deg, knee 0..120 deg.
  Vec4 q_min = Vec4(-0.6981317007977318, 0.0, -0.6981317007977318, 0.0);  // rad
  Vec4 q_max = Vec4::Constant(2.0943951023931953);                        // rad
  // Infinite values disable a limit.

  void validate() const;
};

enum class SolverKind : std::uint8_t { kActiveSet, kIpopt };
const char* to_string(SolverKind kind);

// The VMC's form (the derivation above).
enum class VmcLaw : std::uint8_t {
  kIncremental,  // qdd_des = qdd + (1 + beta) Mb^-1 (tau_int - tau_int_des - Mv qdd)
  kAbsolute,     // qdd_des = Mv^-1 (tau_int - tau_int_des): the paper's; unstable with a wearer's
                 // inertia unless Mv > Mb/2 (for comparisons and a rig without a wearer)
};

// In what the tracking error is weighted (the derivation above).
enum class TrackingMetric : std::uint8_t {
  kTorque,        // W on Mb (qdd - qdd_des): the generalized force by which the command misses
  kAcceleration,  // W on qdd - qdd_des (the first form)
};

struct WeccConfig {
  // The apparent inertia the wearer feels (kg m^2, pitch first): about 15 % of a 75 kg adult's
  // leg about the hip (~2 kg m^2, Winter's segments) and 40 % of his shank and foot
  // about the knee (~0.4), against the X2's 3.5 and 2.2 kg m^2 with the rotors. Smaller is more
  // transparent and leaves a stiff, light wearer less damping margin (above). The pitch's is
  // unused with the torque metric (its row is the wearer's).
  Vec5 virtual_mass = (Vec5() << 2.0, 0.3, 0.15, 0.3, 0.15).finished();
  // Joints 1, the pitch 0: the unactuated pitch's share is the wearer's (torque metric).
  Vec5 tracking_weight = (Vec5() << 0.0, 1.0, 1.0, 1.0, 1.0).finished();
  double regularization = 1e-4;       // lambda, in the objective's units (Nm^-2 for kTorque)
  Vec4 rotor_inertia = Vec4::Zero();  // kg m^2 per joint, reflected; normally the model's
  JointLimits limits;
  // Half of CORC's identified friction (docs/hardware.md), as the paper's "smaller control gains
  // ... as a safety precaution": the values are per device and change with temperature, and
  // over-compensated friction is negative damping; the torque feedback takes a share of the
  // rest. With all of it, the wearer's knee extended faster into the range and velocity limits
  // (340 infeasible ticks per minute of the simulated walk instead of ~20).
  FrictionConfig friction{.scale = 0.5};
  double range_horizon = 0.0;  // s; 0 = the tick's dt
  SolverKind solver = SolverKind::kActiveSet;
  IpoptOptions ipopt;
  VmcLaw vmc_law = VmcLaw::kIncremental;
  // beta in [0, 1) of the incremental law: 0 is the model's inverse dynamics of the measured
  // acceleration alone (open loop in torque); toward 1 the strain gauges correct model and
  // friction errors faster, and the wearer-inertia pole approaches -1. 0.5: half way, a pole
  // magnitude of at most 0.5 from a heavy wearer.
  double torque_feedback = 0.5;
  TrackingMetric tracking_metric = TrackingMetric::kTorque;

  void validate() const;  // throws std::invalid_argument naming the field and the reason
};

// Bits of WeccOutput::active_limits[j]: the limit that binds joint j's command this tick (or is
// violated, when feasible is false).
enum LimitBit : std::uint8_t {
  kLimitTorque = 1 << 0,
  kLimitRate = 1 << 1,
  kLimitPower = 1 << 2,
  kLimitVelocity = 1 << 3,
  kLimitRange = 1 << 4,
};

struct WeccOutput {
  Vec4 motor_torque = Vec4::Zero();             // Nm: the command to the drives (total)
  Vec4 friction_feedforward = Vec4::Zero();     // Nm: its friction part
  Vec5 qdd_desired = Vec5::Zero();              // rad/s^2 from the VMC
  Vec5 qdd_predicted = Vec5::Zero();            // rad/s^2 the model predicts for the command
  std::array<std::uint8_t, 4> active_limits{};  // LimitBit per joint
  Eigen::Vector4d violation = Eigen::Vector4d::Zero();  // rad/s^2 beyond each motion limit
  QpStatus status = QpStatus::kOptimal;                 // of the last solve
  int iterations = 0;                                   // over all solves this tick
  bool feasible = true;                                 // every limit could be met
  bool fallback = false;  // no solution: held the previous command (clamped)
};

class Wecc {
 public:
  explicit Wecc(const WeccConfig& config);
  ~Wecc();
  Wecc(const Wecc&) = delete;
  Wecc& operator=(const Wecc&) = delete;

  const WeccConfig& config() const { return config_; }
  const char* solver_name() const { return solver_->name(); }
  // Forget the previous command (the rate limit then starts from zero torque).
  void reset();

  // One tick's solve: the state from StateEstimator (its dynamics must be valid), the desired
  // interaction torque (from the coupling), dt > 0. Bounded around the last committed command;
  // changes no controller state (only the solver's workspace), so a tick may solve again (the
  // engine does when a fault decouples the exo after its first solve) without the rate box
  // moving with the unsent first answer.
  void solve(const ExoState& state, const Vec5& tau_int_desired, double dt, WeccOutput& out);
  // The command the drives were actually sent this tick (WECC's answer, zero, or what a stop
  // made of it): the next solve's rate box is centred on it.
  void commit(const Vec4& command_sent) { previous_command_ = command_sent; }
  // solve() and commit() of its answer: a controller whose output is always sent as is.
  void step(const ExoState& state, const Vec5& tau_int_desired, double dt, WeccOutput& out) {
    solve(state, tau_int_desired, dt, out);
    commit(out.motor_torque);
  }
  const Vec4& committed() const { return previous_command_; }

  // The QP of the last step (for tests and diagnostics).
  const WeccQp& last_problem() const { return qp_; }

 private:
  void hold_previous(const Vec4& lo, const Vec4& hi, WeccOutput& out) const;

  WeccConfig config_;
  std::unique_ptr<QpSolver> solver_;
  PrioritizedQp prioritized_;
  PrioritizedSolution solution_;
  WeccQp qp_;
  Vec4 previous_command_ = Vec4::Zero();
};

}  // namespace exodyad::control
