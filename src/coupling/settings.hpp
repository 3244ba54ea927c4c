#pragma once
// What the virtual coupling is asked to render, in SI (the script layer converts the therapist's
// units at the edge), and the ranges a caller allows (CouplingLimits: the paper's UI ranges by
// default, the hardware description may change them).
//
// Channels: the coupling acting on user A and the coupling acting on user B are two channels of
// the same law. Bidirectional = both channels with the same gains (eq. 1 and 2 of the paper);
// B follows A = only the channel on B; A follows B = only the channel on A; Asymmetric = both,
// each with its own gains (the paper's future work: a stiffer spring on one user, a softer one on
// the other). Every change moves the applied gains of each channel toward the target at the ramp
// rates, so a direction change is a continuous change of two channels' gains.
#include <cstdint>
#include <numbers>
#include <optional>
#include <string>

#include "model/types.hpp"

namespace exodyad::coupling {

using model::Vec2;
using model::Vec4;
using model::Vec5;

// Index of an actuated joint in a Vec4: [hip_L, knee_L, hip_R, knee_R] = q[1..4].
enum Joint : int { kHipL = 0, kKneeL = 1, kHipR = 2, kKneeR = 3 };

inline constexpr double deg(double degrees) { return degrees * std::numbers::pi / 180.0; }

enum class Space : std::uint8_t { None, Joint, Task };
enum class Direction : std::uint8_t { Bidirectional, BFollowsA, AFollowsB, Asymmetric };
const char* to_string(Space space);
const char* to_string(Direction direction);

// Joint space (eq. 1), diagonal per actuated joint; the backpack entry of tau is always 0.
struct JointGains {
  Vec4 K = Vec4::Zero();   // Nm/rad
  Vec4 C = Vec4::Zero();   // Nm s/rad
  Vec4 q0 = Vec4::Zero();  // rad, neutral of q_A - q_B (A's joint q0 more flexed than B's at rest)
};
// Task space (eq. 2): between the swing ankles, each relative to its own stance ankle; (x, y).
struct TaskGains {
  Vec2 K = Vec2::Zero();   // N/m
  Vec2 C = Vec2::Zero();   // N s/m
  Vec2 r0 = Vec2::Zero();  // m, neutral of r_A - r_B
};
struct Gains {
  JointGains joint;
  TaskGains task;
};

// How fast the applied gains follow the target. A mode change (space) ramps the old coupling out
// to zero gains first, then the new one in.
struct RampRates {
  double joint_k = 50;        // Nm/rad per s (0 -> 100 in 2 s)
  double joint_c = 20;        // Nm s/rad per s
  double joint_q0 = deg(15);  // rad/s
  double task_k = 250;        // N/m per s
  double task_c = 100;        // N s/m per s
  double task_r0 = 0.1;       // m/s
};

// Time-domain passivity observer/controller (Hannaford and Ryu 2002) on the passive part of each
// channel: when the energy it observed goes below -threshold, a variable damper on the relative
// velocity dissipates the excess.
struct PassivitySettings {
  bool enabled = true;
  double threshold = 0.5;         // J
  double max_damping_joint = 5;   // Nm s/rad added at most
  double max_damping_task = 100;  // N s/m added at most
};

// Energy tank (Franken et al. 2011) per channel for the active (negative-stiffness) part: the
// tank holds the energy the channel absorbed (its damping refills it) up to the capacity, and the
// active part fades out as the tank empties, so the energy the channel injects into the dyad stays
// bounded by the initial level (plus what its positive springs store).
struct TankSettings {
  double initial = 2.0;   // J, level when the channel starts from zero gains
  double capacity = 2.0;  // J
};

struct CouplingSettings {
  Space space = Space::None;
  Direction direction = Direction::Bidirectional;
  Gains gains;    // the coupling's gains; in Asymmetric, the channel acting on A
  Gains gains_b;  // Asymmetric only: the channel acting on B
  // Negative stiffness or neutral offsets beyond the cooperative range are rejected unless set.
  bool competitive_enabled = false;
  TankSettings tank;
  RampRates ramp;
  double max_torque_rate = 1000;  // Nm/s per component of each desired tau_int (per tick: * dt)
  double task_fade_time = 0.1;    // s, task-space fade in/out when the stance states (mis)match
  PassivitySettings passivity;
};

struct CouplingLimits {
  // Cooperative ranges: the lab's coupling UI (docs/hardware.md, The paper's coupling).
  double joint_k_max = 100;       // Nm/rad
  double joint_c_max = 40;        // Nm s/rad
  double joint_q0_max = deg(30);  // |q0|, rad
  double task_k_max = 500;        // N/m
  double task_c_max = 200;        // N s/m
  double task_r0_max = 0.3;       // |r0| per axis, m
  // Competitive settings (only with competitive_enabled).
  double joint_k_min_competitive = -50;       // Nm/rad
  double joint_q0_max_competitive = deg(60);  // rad
  double task_k_min_competitive = -250;       // N/m
  double task_r0_max_competitive = 0.5;       // m
  double tank_capacity_max = 10;              // J
  double fade_time_max = 2;                   // s
  // Saturation of each desired tau_int component per exo, Nm: the joints at the X2's rated
  // continuous torque (about 39 Nm = 0.319 Nm x 122.5), the backpack entry at two hips' worth.
  Vec5 torque_limit_a = (Vec5() << 78, 39, 39, 39, 39).finished();
  Vec5 torque_limit_b = (Vec5() << 78, 39, 39, 39, 39).finished();
};

// Why `settings` cannot be applied under `limits` (naming the field, its value and the range), or
// nothing if it can. The script layer shows the reason to protocols and the REPL.
std::optional<std::string> validate(const CouplingSettings& settings, const CouplingLimits& limits);
// Same for the limits themselves (finite, positive saturation, ordered ranges).
std::optional<std::string> validate(const CouplingLimits& limits);

}  // namespace exodyad::coupling
