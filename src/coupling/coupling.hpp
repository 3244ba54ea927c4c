#pragma once
// The virtual physical coupling of two exoskeleton users (the paper's eq. 1-3): desired
// interaction torques tau_int for both exos from both users' states in the same tick.
//
// Pure computation: no clock, no I/O, no allocation in step(). Settings change only through
// set_target() between ticks; every step moves the applied gains toward the target at the ramp
// rates, fades the task space in and out with the stance states, bounds the per-tick change of
// every desired torque component, saturates to the caller's limits, and keeps each channel
// passive (passivity observer/controller) or, for competitive settings, within its energy tank.
//
// Per tick the engine: fills both CouplingInputs (the swing-ankle kinematics for the stance that
// task_stance() names, from model::swing_ankle), calls step(), logs the output.
#include <cstdint>
#include <optional>

#include "coupling/settings.hpp"
#include "model/gait.hpp"
#include "model/model.hpp"

namespace exodyad::coupling {

// One exo's state for one tick.
struct CouplingInput {
  Vec5 q = Vec5::Zero();   // [pitch, hip_L, knee_L, hip_R, knee_R], rad
  Vec5 qd = Vec5::Zero();  // rad/s
  model::GaitState gait;
  // Swing ankle relative to the stance ankle of `swing_stance` (r, rd = J qd, J 2x5 incl. the
  // backpack), used by the task space only. Fill it for Coupling::task_stance().
  model::PointKinematics swing{};
  bool swing_valid = false;
  model::Support swing_stance = model::Support::LeftStance;
};

// The coupling as it acts on one user ("channel"), for the log.
struct ChannelReport {
  Gains applied;                // K, C and neutral actually applied this tick (ramped)
  double observed_energy = 0;   // J, passivity observer of the passive part, relative coordinates,
                                // since the channel last started from zero gains; < 0: injected
  double damping_joint = 0;     // Nm s/rad added by the passivity controller this tick
  double damping_task = 0;      // N s/m added by the passivity controller this tick
  double tank_level = 0;        // J, energy the channel may still inject (active part's budget)
  double active_scale = 1;      // factor the tank put on the active part this tick, [0,1]
  double delivered_energy = 0;  // J the coupling delivered to this user at the port, from the
                                // torques actually commanded, since construction or reset()
  std::uint8_t saturated = 0;   // bit i: component i of tau clamped to its limit
  std::uint8_t rate_limited = 0;  // bit i: component i of tau held to the per-tick bound
};

struct CouplingOutput {
  Vec5 tau_a = Vec5::Zero();  // desired tau_int for exo A (what A's user should apply), Nm
  Vec5 tau_b = Vec5::Zero();
  double task_fade = 0;                                     // task-space factor in [0,1]
  model::Support task_stance = model::Support::LeftStance;  // stance of the task fade
  bool ramping = false;      // applied gains or the fade still moving toward the target
  bool input_fault = false;  // a non-finite input or a bad dt (see step())
  ChannelReport channel[2];  // [0] acts on A, [1] acts on B
};

class Coupling {
 public:
  // Throws std::invalid_argument if the limits are invalid (validate(limits) says why).
  explicit Coupling(const CouplingLimits& limits = {});

  // Throws std::invalid_argument with validate()'s reason; the applied gains then ramp.
  void set_target(const CouplingSettings& settings);
  // The same without the check (which builds strings): for a real-time loop whose producer
  // thread already ran validate(settings, limits()) with these limits. No allocation.
  void set_validated_target(const CouplingSettings& settings);
  const CouplingSettings& target() const { return target_; }
  const CouplingLimits& limits() const { return limits_; }

  // Back to zero applied gains, no fade, fresh observers and tanks, zero previous torques; the
  // target stays (it ramps in again from zero).
  void reset();

  // The stance whose swing-ankle kinematics the next step() needs from both exos, or nothing if
  // the task space is not in use or the stances do not match (and no fade-out is running).
  std::optional<model::Support> task_stance(const model::GaitState& a,
                                            const model::GaitState& b) const;

  // dt: the time since the previous step, s. Inputs with a non-finite value, or a dt that is not
  // > 0, are an input fault (out.input_fault): nothing is computed from them, the torques move
  // toward zero at the rate limit (with a bad dt they hold), the energy accounting restarts.
  void step(const CouplingInput& a, const CouplingInput& b, double dt, CouplingOutput& out);

 private:
  // A channel's torques as a bidirectional pair: [0] on A, [1] on B. The channel on user u renders
  // only component u; the pair is what the passivity observer and the tank account, so a one-sided
  // channel is judged in relative coordinates, like the spring it is (the leader carries no power).
  struct Pair {
    Vec5 t[2] = {Vec5::Zero(), Vec5::Zero()};
  };
  struct Channel {
    Gains applied;
    Pair passive, active;           // this tick's, for next tick's energy accounting
    Pair task_hold_p, task_hold_a;  // last task-space pair at full fade (kinematics lost)
    double observed = 0, tank = 0, damping_joint = 0, damping_task = 0, active_scale = 1;
  };

  bool advance_ramps(double dt);
  void update_fade(const CouplingInput& a, const CouplingInput& b, double dt, bool& kinematics_ok);
  void account_energy(const CouplingInput& a, const CouplingInput& b);
  void compute_channel(int c, const CouplingInput& a, const CouplingInput& b, bool kinematics_ok,
                       double dt);
  void render(int u, const Vec5& raw, double dt, Vec5& tau, ChannelReport& report);

  CouplingLimits limits_;
  CouplingSettings target_;
  Channel ch_[2];
  double fade_ = 0;
  model::Support fade_stance_ = model::Support::LeftStance;
  bool have_prev_ = false;
  Vec5 prev_q_[2] = {Vec5::Zero(), Vec5::Zero()};
  Vec5 prev_tau_[2] = {Vec5::Zero(), Vec5::Zero()};
  double delivered_[2] = {0, 0};
};

}  // namespace exodyad::coupling
