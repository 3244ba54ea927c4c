#pragma once
// Test-side helpers for the coupling tests: an independent closed-form planar kinematics of the
// swing ankle (the model's planar geometry), settings that apply at once, and input builders.
#include <cmath>
#include <numbers>

#include "coupling/coupling.hpp"

namespace exodyad::coupling::testing {

using model::Mat25;
using model::PointKinematics;
using model::Support;

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kDt = 1.0 / 333.0;  // the exos' rate (the paper's 333 Hz)
inline constexpr double kThigh = 0.39;      // m, hw/x2.urdf
inline constexpr double kShank = 0.40;

// Ankle relative to the hip for one leg: thigh = hip - pitch, shank = hip - pitch - knee, angles
// from the downward vertical, positive = distal end forward.
inline Vec2 ankle_from_hip(double pitch, double hip, double knee) {
  const double t = hip - pitch, s = hip - pitch - knee;
  return {kThigh * std::sin(t) + kShank * std::sin(s),
          -kThigh * std::cos(t) - kShank * std::cos(s)};
}
// d(ankle_from_hip)/d(hip); d/d(knee) = -shank part; d/d(pitch) = -d/d(hip).
inline Vec2 d_ankle_d_hip(double pitch, double hip, double knee) {
  const double t = hip - pitch, s = hip - pitch - knee;
  return {kThigh * std::cos(t) + kShank * std::cos(s), kThigh * std::sin(t) + kShank * std::sin(s)};
}
inline Vec2 d_ankle_d_knee(double pitch, double hip, double knee) {
  const double s = hip - pitch - knee;
  return {-kShank * std::cos(s), -kShank * std::sin(s)};
}

// Swing ankle relative to the stance ankle: r = ankle_swing - ankle_stance (both from the hip).
inline Vec2 swing_position(Support stance, const Vec5& q) {
  const Vec2 left = ankle_from_hip(q[0], q[1], q[2]);
  const Vec2 right = ankle_from_hip(q[0], q[3], q[4]);
  return stance == Support::LeftStance ? Vec2(right - left) : Vec2(left - right);
}

inline PointKinematics swing_kinematics(Support stance, const Vec5& q, const Vec5& qd) {
  const int st = stance == Support::LeftStance ? 1 : 3;  // stance leg's hip index
  const int sw = stance == Support::LeftStance ? 3 : 1;
  PointKinematics k{};
  k.r = swing_position(stance, q);
  k.J.setZero();
  const Vec2 h_sw = d_ankle_d_hip(q[0], q[sw], q[sw + 1]);
  const Vec2 h_st = d_ankle_d_hip(q[0], q[st], q[st + 1]);
  k.J.col(sw) = h_sw;
  k.J.col(sw + 1) = d_ankle_d_knee(q[0], q[sw], q[sw + 1]);
  k.J.col(st) = -h_st;
  k.J.col(st + 1) = -d_ankle_d_knee(q[0], q[st], q[st + 1]);
  k.J.col(0) = -(h_sw - h_st);
  k.rd = k.J * qd;
  k.Jdot_qd.setZero();
  return k;
}

// Gains, ramps and the per-tick bound so fast that the target applies on the first tick: the
// law tests see the equations, not the transitions.
inline CouplingSettings immediate(CouplingSettings s) {
  s.ramp = {1e9, 1e9, 1e9, 1e9, 1e9, 1e9};
  s.max_torque_rate = 1e12;
  s.task_fade_time = 0;
  return s;
}

// Saturation that never binds in the law tests.
inline CouplingLimits wide_limits() {
  CouplingLimits l;
  l.torque_limit_a = Vec5::Constant(1e6);
  l.torque_limit_b = Vec5::Constant(1e6);
  return l;
}

inline CouplingInput joint_input(const Vec5& q, const Vec5& qd) {
  CouplingInput in;
  in.q = q;
  in.qd = qd;
  return in;
}

inline CouplingInput task_input(Support stance, const Vec5& q, const Vec5& qd) {
  CouplingInput in = joint_input(q, qd);
  in.gait.contact =
      stance == Support::LeftStance ? model::Contact::LeftStance : model::Contact::RightStance;
  in.swing = swing_kinematics(stance, q, qd);
  in.swing_valid = true;
  in.swing_stance = stance;
  return in;
}

inline Vec5 vec5(double a, double b, double c, double d, double e) {
  return (Vec5() << a, b, c, d, e).finished();
}

}  // namespace exodyad::coupling::testing
