#pragma once
// Kalman filter on position, velocity and acceleration, one independent channel per coordinate,
// fusing a position and a velocity measurement each tick: the joints' encoder angle and drive
// velocity, or the backpack IMU's pitch and gyro rate. Fixed size, no allocation, dt an input of
// every step (the covariance is propagated with the tick's own dt, so jitter is handled exactly).
//
// Why a Kalman filter instead of differentiating the drive velocity: the X2's encoder resolves
// 6.3e-6 rad at the joint (250880 counts per 90 deg), a quantization noise of
// 1.8e-6 rad std, while the drive's velocity is noisy (~0.02 rad/s). Differentiated over a 3 ms
// tick, the drive velocity gives ~9 rad/s^2 of acceleration noise per sample; the encoder angle's
// second difference gives ~0.5 rad/s^2. The filter weighs both by their noise and adds a motion
// model, so the acceleration it reports is smooth without the lag of a low-pass on a derivative
// (a constant-acceleration motion is tracked without lag in all three states).
//
// Model per channel, state x = [q, qd, qdd], white jerk of spectral density jerk_density^2:
//   x+ = F x + w,  F = [1 dt dt^2/2; 0 1 dt; 0 0 1],
//   Q = jerk_density^2 [dt^5/20 dt^4/8 dt^3/6; dt^4/8 dt^3/3 dt^2/2; dt^3/6 dt^2/2 dt].
// The jerk density sets the bandwidth: with a position measurement of std r the acceleration
// estimate's bandwidth is about (jerk_density / r)^(1/3) rad/s.
//
// Impacts: a heel strike (or an end stop) changes the velocity within a fraction of a tick; the
// jerk model would spread that step over its bandwidth as a spurious acceleration pulse (hundreds
// of rad/s^2, which a controller compensating inertia would then push with). When the velocity
// innovation exceeds impulse_gate standard deviations of its prediction, the channel treats the
// step as an impulse: it takes the measured position and velocity, starts its acceleration afresh
// (rest, with the start-up uncertainty: not spread from the step, not kept from before it), and
// reports the impulse (the interaction-torque estimate must not attribute a ground impact to the
// wearer).
//
// Numerics: the covariance is kept in scaled units [rad, rad/s x T, rad/s^2 x T^2], T = 10 ms,
// so that its entries are within a few orders of magnitude of each other despite the encoder's
// 1e-12 rad^2 variance; measurements are processed one at a time (scalar updates) in the
// symmetric form P -= (P h)(P h)' / s.
#include <Eigen/Core>
#include <array>
#include <cmath>

namespace exodyad::control {

struct KinematicChannelNoise {
  double position = 2e-5;     // rad, std of the position measurement
  double velocity = 0.02;     // rad/s, std of the velocity measurement
  double jerk_density = 1.0;  // rad/s^3 / sqrt(Hz): sqrt of the white-jerk spectral density
  double impulse_gate = 8.0;  // velocity innovation, in predicted std, beyond which a step is an
                              // impulse; +inf disables

  void validate(const char* where) const;  // throws std::invalid_argument naming the field
};

template <int Dim>
class KinematicKalman {
 public:
  using Vec = Eigen::Matrix<double, Dim, 1>;

  explicit KinematicKalman(const std::array<KinematicChannelNoise, Dim>& noise) : noise_(noise) {
    for (const auto& n : noise_) n.validate("KinematicKalman");
    reset();
  }

  void reset() {
    primed_ = false;
    q_.setZero();
    qd_.setZero();
    qdd_.setZero();
    impulse_.fill(false);
  }
  bool primed() const { return primed_; }

  // One tick: measured positions and velocities; channels whose bit in `measured` is clear are
  // only predicted (e.g. an invalid IMU sample). The first step initializes the measured channels
  // at rest acceleration with the measurement noise as their uncertainty.
  void step(const Vec& q, const Vec& qd, double dt, unsigned measured = ~0u) {
    impulse_.fill(false);
    for (int i = 0; i < Dim; ++i) {
      const bool has = (measured >> i) & 1u;
      if (!primed_) {
        initialize(i, has ? q[i] : 0.0, has ? qd[i] : 0.0);
        continue;
      }
      predict(i, dt);
      if (has) update(i, q[i], qd[i]);
    }
    primed_ = true;
  }

  const Vec& position() const { return q_; }
  const Vec& velocity() const { return qd_; }
  const Vec& acceleration() const { return qdd_; }
  // Channel i detected an impulse on the last step.
  bool impulse(int i) const { return impulse_[static_cast<std::size_t>(i)]; }
  bool any_impulse() const {
    for (bool b : impulse_) {
      if (b) return true;
    }
    return false;
  }
  // Standard deviations of the current estimates of channel i (for tests and diagnostics).
  double velocity_std(int i) const { return std::sqrt(p_[i][3]) / kScale; }
  double acceleration_std(int i) const { return std::sqrt(p_[i][5]) / (kScale * kScale); }

 private:
  // Scaled state: [q, qd T, qdd T^2]; the symmetric covariance as [00 01 02 11 12 22].
  static constexpr double kScale = 0.01;
  using Cov = std::array<double, 6>;

  void initialize(int i, double q, double qd) {
    const KinematicChannelNoise& n = noise_[static_cast<std::size_t>(i)];
    q_[i] = q;
    qd_[i] = qd;
    qdd_[i] = 0.0;
    const double sv = n.velocity * kScale;
    p_[i] = {n.position * n.position, 0.0, 0.0, sv * sv, 0.0, unknown_acceleration_variance()};
  }
  // The acceleration is unknown at start and after an impulse: of the order of a gait's (tens
  // of rad/s^2), in scaled units.
  static constexpr double unknown_acceleration_variance() {
    const double sa = 50.0 * kScale * kScale;
    return sa * sa;
  }

  void predict(int i, double dt) {
    const KinematicChannelNoise& n = noise_[static_cast<std::size_t>(i)];
    const double t = dt / kScale;  // dt in units of T
    // State.
    q_[i] += dt * qd_[i] + 0.5 * dt * dt * qdd_[i];
    qd_[i] += dt * qdd_[i];
    // Covariance: P = F P F' + Q in scaled units (F = [1 t t^2/2; 0 1 t; 0 0 1]).
    Cov& p = p_[i];
    const double h = 0.5 * t * t;
    // Rows of F P.
    const double a00 = p[0] + t * p[1] + h * p[2], a01 = p[1] + t * p[3] + h * p[4],
                 a02 = p[2] + t * p[4] + h * p[5];
    const double a11 = p[3] + t * p[4], a12 = p[4] + t * p[5];
    const double a22 = p[5];
    Cov next;
    next[0] = a00 + t * a01 + h * a02;
    next[1] = a01 + t * a02;
    next[2] = a02;
    next[3] = a11 + t * a12;
    next[4] = a12;
    next[5] = a22;
    // White jerk: q_c = (jerk_density T^3)^2 per unit of scaled time.
    const double qc = std::pow(n.jerk_density * kScale * kScale * kScale, 2) / kScale;
    next[0] += qc * std::pow(t, 5) / 20.0;
    next[1] += qc * std::pow(t, 4) / 8.0;
    next[2] += qc * t * t * t / 6.0;
    next[3] += qc * t * t * t / 3.0;
    next[4] += qc * t * t / 2.0;
    next[5] += qc * t;
    p = next;
  }

  void update(int i, double zq, double zv) {
    const KinematicChannelNoise& n = noise_[static_cast<std::size_t>(i)];
    Cov& p = p_[i];
    const double rq = n.position * n.position;
    const double sv = n.velocity * kScale;
    const double rv = sv * sv;
    const double yv = (zv - qd_[i]) * kScale;
    if (yv * yv > n.impulse_gate * n.impulse_gate * (p[3] + rv)) {
      // An impulse: the velocity stepped (an impact, or a sample that came late). Take the
      // measurements; the acceleration across the step is unknown again, as at start. Keeping
      // it instead chains impulses: when the kept value is wrong (a late sample's catch-up
      // makes it so) each next tick contradicts it, is an impulse too, and never corrects it.
      impulse_[static_cast<std::size_t>(i)] = true;
      q_[i] = zq;
      qd_[i] = zv;
      qdd_[i] = 0.0;
      p = {rq, 0.0, 0.0, rv, 0.0, unknown_acceleration_variance()};
      return;
    }
    // Position (h = [1 0 0]), then velocity (h = [0 1 0] in scaled units).
    scalar_update(i, p[0], p[1], p[2], p[0] + rq, zq - q_[i]);
    scalar_update(i, p[1], p[3], p[4], p[3] + rv, (zv - qd_[i]) * kScale);
  }

  // One scalar measurement: P h = (c0, c1, c2), innovation variance s = h'P h + r, innovation y
  // (scaled units).
  void scalar_update(int i, double c0, double c1, double c2, double s, double y) {
    Cov& p = p_[i];
    q_[i] += c0 / s * y;
    qd_[i] += c1 / s * y / kScale;
    qdd_[i] += c2 / s * y / (kScale * kScale);
    p[0] -= c0 * c0 / s;
    p[1] -= c0 * c1 / s;
    p[2] -= c0 * c2 / s;
    p[3] -= c1 * c1 / s;
    p[4] -= c1 * c2 / s;
    p[5] -= c2 * c2 / s;
  }

  std::array<KinematicChannelNoise, Dim> noise_;
  std::array<Cov, Dim> p_{};
  Vec q_ = Vec::Zero(), qd_ = Vec::Zero(), qdd_ = Vec::Zero();
  std::array<bool, Dim> impulse_{};
  bool primed_ = false;
};

}  // namespace exodyad::control
