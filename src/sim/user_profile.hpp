#pragma once
// A simulated exoskeleton user: body, personal gait pattern, joint impedance toward it, trunk
// balance, and how the gait phase responds to felt torques. Plain data with checks; the script
// layer fills it from hw/users/*.lua (the same keys as the fields, see user_profile_fields()).
//
// Defaults are those of the paper's user A (hw/users/paper-a.lua); paper_user_b() is user B.
// Units SI: m, kg, s, rad, Nm.
#include <span>
#include <string>

#include "model/model.hpp"
#include "sim/gait_pattern.hpp"

namespace exodyad::sim {

struct UserProfile {
  std::string name = "A";

  // Body. The paper does not report its users' stature; 1.80 m / 75 kg is a typical adult man
  // (uncertain). Segment masses and mass distribution follow from these (body_segments()).
  double height = 1.80;  // m
  double mass = 75.0;    // kg

  // Gait pattern: Winter's normal-speed hip and knee angles (Winter 2009), re-timed to the
  // stance fraction, scaled about their cycle mean by the ROM scales and shifted by the offsets.
  double stride_time = 2.4;       // s; roughly 1.8..2.6 s at the paper's 0.8 km/h
  double stance_fraction = 0.70;  // of the cycle; roughly 68..75 % near 0.2 m/s
  double stride_time_cv = 0.02;   // coefficient of variation of the stride time; healthy adults
                                  // 1..3 % (Hausdorff et al. 1996, J Appl Physiol 80(5))
  double hip_rom_scale = 1.0;     // of Winter's hip range (40 deg)
  double knee_rom_scale = 1.0;    // of Winter's knee range (57 deg)
  double hip_offset = 0.0;        // rad, added to the scaled hip pattern
  double knee_offset = 0.0;       // rad, added to the scaled knee pattern
  double trunk_lean = 0.0;        // rad, the backpack pitch the user keeps (positive forward)

  // Joint impedance toward the pattern, per leg, blended smoothly between the leg's stance and
  // swing. Hip swing: van der Kooij et al. 2022 at 0.5 m/s, 34..66 Nm/rad and 1.9..4.6 Nm s/rad
  // (mid values); no stance value is published, the swing value is kept (assumption). Knee: small
  // in swing (0..3.5 Nm/rad), large in stance (quasi-stiffness 140..290 Nm/rad), Winter 2009; the
  // knee dampings are assumptions.
  double hip_stiffness_swing = 50.0;     // Nm/rad
  double hip_damping_swing = 3.25;       // Nm s/rad
  double hip_stiffness_stance = 50.0;    // Nm/rad
  double hip_damping_stance = 3.25;      // Nm s/rad
  double knee_stiffness_swing = 2.0;     // Nm/rad
  double knee_damping_swing = 0.5;       // Nm s/rad
  double knee_stiffness_stance = 200.0;  // Nm/rad
  double knee_damping_stance = 5.0;      // Nm s/rad

  // Trunk balance (modelling assumption): with point feet, the stance ankle is the root of the
  // dynamics and the pitch coordinate rotates the whole body about it. The user's stance ankle
  // and trunk muscles are lumped into one torque on the pitch coordinate: the gravity moment at
  // the current posture, the inertial feedforward of the pattern and a PD toward trunk_lean
  // (the ankle-torque PD of quiet-stance models, Peterka 2002, J Neurophysiol 88, with gravity
  // cancelled), limited to balance_torque_max (beyond it the user falls).
  double balance_stiffness = 600.0;    // Nm/rad
  double balance_damping = 200.0;      // Nm s/rad
  double balance_torque_max = 1500.0;  // Nm
  // Stance ankle (ankle strategy): with point feet the body's progression over the stance foot
  // is a rotation about the ankle; the user's ankle holds it to the pattern with a PD on the
  // shank's angle over the foot. Ankle quasi-stiffness in stance is about 5 Nm/rad per kg
  // (Shamaei, Sawicki and Dollar 2013, PLoS ONE 8(3)); the damping is an assumption.
  double ankle_stiffness = 400.0;  // Nm/rad
  double ankle_damping = 150.0;    // Nm s/rad

  // Gait phase: d(phase)/dt = 1 / stride_time (with variability) + phase_sensitivity *
  // dq_ref/dphase . felt_torque / <|dq_ref/dphase|^2>: a torque that pushes along the pattern
  // advances the phase (phase-adaptive oscillators, Righetti, Buchli and Ijspeert 2006, Physica D
  // 216; gait entrainment by periodic torque, Ahn and Hogan 2012, PLoS ONE 7(3)). A torque
  // K * dq/dphase * dphi shifts the phase at the rate phase_sensitivity * K * dphi, i.e.
  // phase_sensitivity = 1 / (tau K): with the hip stiffness K = 50 Nm/rad, the user re-times his
  // gait to a sustained push within tau = 0.4 s, about one swing (uncertain; the coupled
  // synchronization depends on it: tests/sim/test_walk.cpp, the coupled pair).
  double phase_sensitivity = 0.05;  // rad / (N m s)
  double felt_torque_cutoff = 2.0;  // Hz, low-pass on the felt torque before it moves the phase

  // Motor noise: a coloured (first-order) random torque per joint, so that no two strides are
  // identical (uncertain magnitude).
  double motor_noise = 1.0;       // Nm, standard deviation
  double motor_noise_time = 0.1;  // s, correlation time
  // How well the user's internal model predicts his own body's torques along the pattern
  // (1 = exactly; the rest is left to the impedance).
  double feedforward_scale = 1.0;
  // Locomotor adaptation: stride by stride, the user adds to his feedforward what his impedance
  // had to supply at the same phase of the previous stride, u+ = retention * u + rate * feedback
  // (the trial-by-trial model of locomotor adaptation to force fields, Emken et al. 2007,
  // J Neurophysiol 97), so that he learns the exo's residual dynamics (and, partly, a partner's
  // periodic push) within a few strides; a sustained disturbance is learned to the fraction
  // rate / (1 - retention + rate). 0 disables. Values uncertain.
  // Off by default: how fast users adapt while coupled to a partner is unknown, and with it they
  // partly learn to resist the coupling.
  double adaptation_rate = 0.0;        // per stride
  double adaptation_retention = 0.95;  // per stride

  // Throws std::invalid_argument "user profile 'A': <field> must be ... (got ...)".
  void validate() const;
};

// The paper's users (ICORR 2023, Kucuktabak et al.): A walked with the larger range of motion;
// B with a smaller hip and knee range of motion and shorter, quicker steps. See the .cpp and
// hw/users/paper-*.lua for where each number comes from.
UserProfile paper_user_a();
UserProfile paper_user_b();

// The numeric fields, for loaders (script layer) and for checking hw/users/*.lua.
struct UserProfileField {
  const char* name;
  double UserProfile::*member;
  const char* unit;
};
std::span<const UserProfileField> user_profile_fields();

// The user's gait pattern for one leg (both legs use it, the right one half a cycle later).
GaitPattern gait_pattern(const UserProfile& user);

// The user's body segments (Winter 2009 anthropometrics), attached to the exoskeleton's links
// of the given lengths: trunk = head, arms and trunk (HAT) on the backpack link, thigh, and shank
// with the foot rigidly attached (the X2's ankle is not a coordinate of the model).
struct BodySegments {
  model::SegmentInertia trunk, thigh, shank;
};
BodySegments body_segments(const UserProfile& user, double thigh_length, double shank_length);

}  // namespace exodyad::sim
