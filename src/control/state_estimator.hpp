#pragma once
// Per-exo estimation each tick: signal conditioning, backpack pitch, gait state, and the
// interaction torque over the whole gait cycle.
//
// Interaction torque (the user on the exo, docs/architecture.md): from the link dynamics,
//     tau_int = M qdd + Cqd + g - S' tau_strain,
// with the stance-blended model (alpha from the gait estimator; the hanging model while flying,
// by default). This extends public CORC's tau_int = -S' tau_strain + g(q), valid only with both
// feet off the ground (CORC X2Robot::updateInteractionForce).
//
// Kinematics, two methods:
// - kKalman (default): KinematicKalman per coordinate on the encoder angle and the drive
//   velocity (joints), the IMU pitch and the gyro rate (pitch). Its acceleration has no lag for
//   motion of constant acceleration and a fraction of a differentiated velocity's noise; the
//   strain torque is used as sampled (the filter's estimate is of the same instant). An impact
//   (a velocity step beyond the filter's gate, KinematicKalman) holds the interaction estimate
//   for that tick: a ground or end-stop impulse is not the wearer's torque (for at most
//   impulse_hold_max of consecutive impulse ticks).
//   The unactuated pitch: differentiating the gyro (0.01 rad/s of noise) is the noisiest signal
//   of all, and in stance WECC multiplies it by the stance hip's coupling to the pitch (~11
//   kg m^2). Its acceleration follows from its own row of the dynamics instead,
//     qdd_0 = (tau_int_0 - Cqd_0 - g_0 - M_0j qdd_j) / M_00,
//   with the encoders' joint accelerations and tau_int_0, the wearer's torque on the backpack
//   (a trunk: slow), estimated from that row with the gyro's acceleration and low-passed at
//   pitch_torque_cutoff_hz. (Measured in the simulated walk with the noisy sensors: the
//   command's change per tick from 7.7 to 2.5 Nm RMS.)
//   This is what a generalized-momentum observer (De Luca et al.) computes in discrete time: its
//   residual r_k = K_o (p_k - sum (S'tau + C'qd - g + r) dt), p = M qd, is the first-order low
//   pass (K_o) of M_mid (qd_k - qd_{k-1}) / dt + Cqd + g - S' tau_strain, so it too rests on
//   the velocity's quality; the filter's acceleration is that velocity's best derivative.
// - kFilteredDifference (the first method): qd is low-passed (Butterworth, velocity_cutoff_hz)
//   and qdd is its backward difference over the last tick, i.e. the mean acceleration over the
//   interval in which the previous command was held; the strain sample at the end of that
//   interval is the torque over it (the command is held, zero-order). The strain torques pass
//   through the same low-pass, so M qdd and S' tau_strain are aligned and their difference is
//   the filtered interaction torque alone. The qdd reported in ExoState is the difference
//   low-passed at acceleration_cutoff_hz (for the coupling and the log).
// Either way the raw estimate is then low-passed again (interaction_cutoff_hz).

#include "control/exo_state.hpp"
#include "control/filters.hpp"
#include "control/gait_estimator.hpp"
#include "control/imu.hpp"
#include "control/kinematic_kalman.hpp"

namespace exodyad::control {

enum class FlyingModel : std::uint8_t {
  kHanging,  // both feet off the ground: the exo hangs from the hip (a test frame, a lifted user)
  kBlended,  // keep blending the two stance models with the last stance factor
};

enum class KinematicsMethod : std::uint8_t {
  kKalman,              // KinematicKalman: encoder angle + drive velocity, IMU pitch + gyro
  kFilteredDifference,  // Butterworth velocity and its backward difference (the first method)
};

// The defaults are the hardware description's (hw/*.lua) defaults; each with its reason.
struct EstimatorConfig {
  KinematicsMethod kinematics = KinematicsMethod::kKalman;
  // Joints: position 2e-5 rad, the encoder's quantization (250880 counts per 90 deg:
  // 1.8e-6 rad std) plus the sampled angle's timing jitter (10 us at 2 rad/s); told a 2e-6 rad
  // encoder that really had 1e-4 rad of noise, the filter passed the noise into the command
  // (tests/control: 10 Nm per tick), while 2e-5 costs little when the encoder is exact.
  // Velocity 0.02 rad/s, the drive's velocity noise. Jerk density 10 rad/s^3/sqrt(Hz): a
  // bandwidth of ~80 rad/s on that encoder, a few ms of lag at gait frequencies. In the
  // simulated walk with the noisy sensors: 30 is a little more transparent (hips 6.9 instead of
  // 7.1 Nm RMS) for 3.7 instead of 2.1 Nm per tick of command change; 3 lags (hips 15 Nm).
  KinematicChannelNoise joint_noise{2e-5, 0.02, 10.0, 8.0};
  // Pitch: 3e-3 rad for the IMU's orientation (the simulator's assumption; no public figure),
  // 0.01 rad/s for its gyro. Its acceleration enters only the wearer's backpack torque (above);
  // jerk density 10 as for the joints (in the walk: 3 lags, hips 11 Nm; 100 passes noise).
  KinematicChannelNoise pitch_noise{0.003, 0.01, 10.0, 8.0};
  double velocity_cutoff_hz = 40.0;      // kFilteredDifference
  double acceleration_cutoff_hz = 20.0;  // kFilteredDifference
  // 20 Hz: gait's interaction torques are below 10 Hz; with the incremental VMC this estimate
  // enters the command only through the torque feedback (beta), so its lag is not critical.
  double interaction_cutoff_hz = 20.0;
  // 5 Hz: the wearer's torque on the backpack (kKalman; above). In the simulated walk with the
  // noisy sensors: 2 Hz lags the trunk (hips 8.6 instead of 7.8 Nm RMS), 10 Hz passes more of
  // the gyro (3.5 instead of 2.5 Nm per tick of command change).
  double pitch_torque_cutoff_hz = 5.0;
  // 0.02 s: the longest the interaction estimate is held through consecutive impulse ticks. An
  // impact's velocity step takes one or two ticks; impulses that go on (a drive's velocity
  // noisier than joint_noise says, or samples that keep coming late) would otherwise leave WECC
  // on a frozen interaction torque: after the bound the estimate follows the measurements again.
  double impulse_hold_max = 0.02;
  GaitConfig gait;
  ImuMounting imu;
  FlyingModel flying_model = FlyingModel::kHanging;

  void validate() const;  // throws std::invalid_argument naming the field and the reason
};

class StateEstimator {
 public:
  // The model must outlive the estimator.
  StateEstimator(const model::ExoModel& model, const EstimatorConfig& config);
  const EstimatorConfig& config() const { return config_; }
  void reset();

  // One tick. A measurement with non-finite joint values leaves the filters untouched and
  // repeats the last state with valid = false, and the next step spans the skipped time too;
  // an invalid IMU sample keeps the last pitch.
  void step(const ExoMeasurement& measurement, double dt, ExoState& out);

 private:
  const model::ExoModel& model_;
  model::ModelData data_;
  EstimatorConfig config_;
  GaitEstimator gait_;
  KinematicKalman<5> kalman_;
  Butterworth2<5> velocity_;
  Butterworth2<5> acceleration_;
  Butterworth2<4> strain_;
  Butterworth2<5> interaction_;
  Vec5 qd_previous_ = Vec5::Zero();
  double pitch_ = 0.0;
  double pitch_rate_ = 0.0;
  double pitch_torque_ = 0.0;  // the wearer's, on the backpack (Kalman method)
  bool primed_ = false;
  ExoState last_;
  double skipped_ = 0.0;  // s of steps skipped for a missing value, added to the next one
  double held_ = 0.0;     // s the interaction estimate has been held through impulses
};

}  // namespace exodyad::control
