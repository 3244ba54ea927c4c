#pragma once
// The simulated user as a controller of his own body: a gait phase oscillator, the personal
// pattern as the reference of both legs (the right leg half a cycle after the left), feedforward
// torques from an internal model of his own body along the pattern, joint impedance toward it,
// trunk balance, and motor noise.
//
// Heel strikes happen at defined phases: the left at phase 0, the right at 0.5. The body weight
// moves from the trailing to the leading foot during the double stance that follows (the first
// stance_fraction - 0.5 of each half cycle); the left foot's share is the stance factor, which
// weights the left-stance and right-stance dynamics (model::compute_blended_dynamics, as the
// control layer models double stance), so walker and plant always agree on the support.
//
// Per control period: begin_period() (felt torque, noise); per substep: torques() at the current
// state, then advance() the phase. No allocation after construction except in
// set_visual_reference().
#include <array>
#include <cstdint>
#include <memory>
#include <optional>

#include "model/model.hpp"
#include "sim/gait_pattern.hpp"
#include "sim/rng.hpp"
#include "sim/user_profile.hpp"

namespace exodyad::sim {

using model::Vec2;
using model::Vec4;
using model::Vec5;

// The user's muscle torques of one substep as generalized forces on the 5 coordinates (hips and
// knees; the pitch: trunk balance; the stance ankle's torque enters pitch, hip and knee of the
// stance leg), and their local stiffness and damping (-d force/dq, -d force/dqd, symmetric
// positive semi-definite), which the plant integrates implicitly.
struct HumanTorques {
  Vec5 force = Vec5::Zero();  // Nm
  model::Mat5 stiffness = model::Mat5::Zero();
  model::Mat5 damping = model::Mat5::Zero();
  bool balance_saturated = false;
};

// Visual feedback: a displayed reference path for one ankle that the user tracks.
// The path is converted to joint angles (two-link inverse kinematics at the user's trunk lean)
// and the user's pattern for that leg moves toward it: weight w -> gain, first order with the
// time constant, starting after the visuomotor delay (dead time).
// Human-like choices (the visual feedback of the display layer):
// - phase: none. The whole periodic path is on the screen and the user walks it with his own
//   gait phase: predictable periodic targets are tracked without the feedback delay's lag
//   (predictive tracking, Stark 1968). A phase lag of the tracked pattern would instead make
//   the tracking leg late against the other and the stance timing, an asymmetry of its own.
// - the ground: the displayed loop is registered to the user's own lowest ankle position (his
//   stance foot on the belt). A path scaled about its centre (display::ReferenceTrajectory) puts
//   its stance part 1 cm below anything his leg reaches (three quarters of the paper's
//   +35 %/+20 % path lie beyond it); on a treadmill he cannot lower his stance ankle in the hip
//   frame, so he keeps the loop's bottom where his foot is and the whole vertical enlargement
//   goes into foot clearance in swing (the increased knee and hip flexion that the scaled path
//   of Marchal-Crespo et al. 2019, Front Neurosci 13:61, the paper's model, was meant to ask
//   for). Without it the path asks the knee for +1 deg of peak flexion; with it, +4 deg.
// - delay: 0.2 s before the user responds to a reference that appears (visual feedback
//   corrections start 150..250 ms after a change, Franklin and Wolpert 2011, Neuron 72:425).
// - time constant: 7.5 s, about three strides of the paper's slow treadmill gait (2.4 s): the
//   fast, within-a-few-strides component of locomotor adaptation (Reisman et al. 2005,
//   J Neurophysiol 94:2403).
// - gain: 1, the user means to follow the whole path; what he misses comes from his impedance
//   and the exo in the plant (tests/sim/test_visual_tracking: about 0.8 of the displayed
//   change of the ankle's fore-aft excursion is reached).
// A new reference replaces the tracked path at once (its weight is where it was); clearing it
// lets the weight decay with the time constant.
struct VisualReference {
  static constexpr int kSamples = 100;
  model::Leg leg = model::Leg::Left;
  // Ankle relative to the hip joint centre, gravity-aligned (x forward, y up), m, at the leg's
  // phases i / kSamples (0 = that leg's heel strike): the frame of model::ankle_from_hip.
  // Points beyond the leg's reach are tracked as closely as it allows (a straight knee).
  std::array<Vec2, kSamples> ankle = [] {
    std::array<Vec2, kSamples> zero;  // (Eigen's default constructor does not initialize)
    zero.fill(Vec2::Zero());
    return zero;
  }();
  double gain = 1.0;           // [0, 1]: share of the displayed path in the leg's pattern
  double time_constant = 7.5;  // s, how fast the user takes it over
  double delay = 0.2;          // s, before the user starts to respond to it
};

// Feedforward torques of the user's own body along a pattern: M(q_ref) q_ref'' + C(q_ref, q_ref')
// q_ref' (to be multiplied by the squared phase rate), g(q_ref) and its gradient dg/dq(q_ref),
// in the support blended by the pattern's stance factor, tabulated over the cycle and
// interpolated linearly. With the gradient the user compensates his own weight at the posture he
// is in (g(q_ref) + dg/dq (q - q_ref)), not at the one he intends: in the stance coordinates the
// stance hip carries the body's weight moment about the ankle, which changes with the trunk's
// pitch far faster than any hip stiffness could follow.
struct Feedforward {
  Vec5 inertial = Vec5::Zero();
  Vec5 gravity = Vec5::Zero();
  model::Mat5 gravity_gradient = model::Mat5::Zero();
};

class FeedforwardTable {
 public:
  static constexpr int kSamples = 256;
  void build(const model::ExoModel& body, model::ModelData& data, const GaitPattern& left,
             const GaitPattern& right, double trunk_lean, double stance_fraction);
  void lookup(double phase, Feedforward& out) const;

 private:
  std::array<Feedforward, kSamples + 1> table_{};
};

// g(q) and dg/dq (central differences) of a model with the stance factor alpha.
void gravity_and_gradient(const model::ExoModel& model, model::ModelData& data, double alpha,
                          const Vec5& q, Vec5& g, model::Mat5& gradient);

// The lowest ankle height relative to the hip (m, negative: below it) over a pattern's cycle, the
// pattern's hip and knee at a trunk lean, with the given segment lengths.
double lowest_ankle_height(const GaitPattern& pattern, double trunk_lean, double thigh_length,
                           double shank_length);

// The left foot's share of the body weight at a phase of the cycle (1 = left single stance).
double stance_factor_at(double phase, double stance_fraction);

class Walker {
 public:
  // body: the user's body alone as a model (his segments as the mechanism's bodies, the exo's
  // link lengths); it must outlive the walker. initial_phase in [0, 1). walking = false: the user
  // stands (set_walking starts him). Throws std::invalid_argument for a bad profile.
  Walker(const UserProfile& user, const model::ExoModel& body, double initial_phase, bool walking,
         std::uint64_t seed);
  ~Walker();
  Walker(const Walker&) = delete;
  Walker& operator=(const Walker&) = delete;

  const UserProfile& profile() const { return user_; }
  double phase() const { return phase_; }
  double phase_rate() const { return phase_rate_; }  // cycles/s, of the last torques() call
  bool walking() const { return walking_; }
  double onset() const { return onset_; }  // 0 standing .. 1 walking
  // The left foot's share of the body weight (the weight of the left-stance dynamics), and the
  // support that carries most of it.
  double stance_factor() const;
  model::Support support() const;
  // Start or stop walking; the gait fades in (or out) over one stride.
  void set_walking(bool walking) { walking_ = walking; }

  // Once per control period of length dt: felt_torque = torque the exo applies to the user at
  // the hips and knees (= -tau_int), low-pass filtered into the phase dynamics; noise advanced.
  void begin_period(const Vec4& felt_torque, double dt);
  // Per substep: torques at (q, qd). pitch_gravity = g[pitch] of the whole plant (exo and user)
  // at q with the current stance factor: the gravity moment the balance holds.
  void torques(const Vec5& q, const Vec5& qd, double pitch_gravity, HumanTorques& out);
  // Per substep after integration: advances the phase by h; the leg whose heel struck, if any.
  std::optional<model::Leg> advance(double h);

  // Reference posture and velocity at the current phase (pitch = trunk lean).
  void reference(Vec5& q, Vec5& qd) const;

  // Throws std::invalid_argument naming what set_visual_reference() would refuse.
  void check_visual_reference(const VisualReference& reference) const;
  void set_visual_reference(const VisualReference& reference);
  void clear_visual_reference() { visual_target_ = 0, visual_dead_time_ = 0; }
  double visual_weight() const { return visual_weight_; }

  // The learned feedforward (adaptation) at a phase, Nm per joint.
  Vec4 learned_feedforward(double phase) const;
  static constexpr int kAdaptationBins = 50;

 private:
  void pattern_reference(double phase, const GaitPattern& left, const GaitPattern& right, Vec5& q,
                         Vec5& dq, Vec5& ddq) const;
  void blended_reference(double phase, Vec5& q, Vec5& dq, Vec5& ddq) const;

  UserProfile user_;
  const model::ExoModel& body_;
  std::unique_ptr<model::ModelData> data_;
  GaitPattern pattern_;
  GaitPattern visual_pattern_;
  model::Leg visual_leg_ = model::Leg::Left;
  double visual_weight_ = 0, visual_target_ = 0, visual_time_constant_ = 1;
  double visual_pending_target_ = 0, visual_dead_time_ = 0;  // the target after the delay
  FeedforwardTable own_table_, visual_table_;
  Vec5 standing_q_ = Vec5::Zero();
  Feedforward standing_;
  double mean_pattern_speed2_ = 1;  // <|dq_joints/dphase|^2> over the own pattern
  Rng rng_;

  double phase_ = 0, phase_rate_ = 0;
  bool walking_ = true;
  double onset_ = 1;
  double omega_ = 0;            // cycles/s without the felt torque
  double frequency_noise_ = 0;  // relative
  Vec4 motor_noise_ = Vec4::Zero();
  Vec4 felt_ = Vec4::Zero();  // filtered felt torque
  // Adaptation: learned feedforward per phase bin, and the feedback accumulated in the bin the
  // phase is in.
  std::array<Vec4, kAdaptationBins> learned_;  // zeroed in the constructor
  Vec4 feedback_sum_ = Vec4::Zero();
  double feedback_time_ = 0;
  int feedback_bin_ = -1;
  Vec4 last_feedback_ = Vec4::Zero();
};

}  // namespace exodyad::sim
