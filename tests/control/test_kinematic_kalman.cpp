// KinematicKalman: exact tracking of a constant acceleration (the closed form of the motion) with
// a jittery dt, noise far below the former differentiation on the X2's sensors, impacts as
// velocity steps, prediction of unmeasured channels, long-run numerics, bad configuration.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "control/filters.hpp"
#include "control/kinematic_kalman.hpp"

namespace exodyad::control {
namespace {

using Vec1 = Eigen::Matrix<double, 1, 1>;

Vec1 v1(double x) { return Vec1::Constant(x); }

KinematicChannelNoise x2_joint() {
  KinematicChannelNoise n;
  n.position = 1.8e-6;  // 250880 counts per 90 deg: 6.26e-6 rad, / sqrt(12)
  n.velocity = 0.02;
  n.jerk_density = 10.0;
  return n;
}

TEST(KinematicKalman, ConstantAccelerationIsTrackedWithoutLagDespiteJitter) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> jitter(0.0025, 0.0035);
  const double q0 = 0.3, v0 = -0.5, a = 4.0;
  KinematicKalman<1> filter({x2_joint()});
  double t = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const double dt = k == 0 ? 0.003 : jitter(rng);
    if (k > 0) t += dt;
    filter.step(v1(q0 + v0 * t + 0.5 * a * t * t), v1(v0 + a * t), dt);
  }
  EXPECT_NEAR(filter.acceleration()[0], a, 1e-4 * a);
  EXPECT_NEAR(filter.velocity()[0], v0 + a * t, 1e-7);
  EXPECT_NEAR(filter.position()[0], q0 + v0 * t + 0.5 * a * t * t, 1e-9);
  EXPECT_FALSE(filter.any_impulse());
}

// The X2's sensors on a gait-like motion (two harmonics): the encoder quantized, the drive
// velocity with 0.02 rad/s of noise. The former method (Butterworth velocity at 40 Hz, its
// backward difference, low-passed at 20 Hz) against the filter, both against the true
// acceleration.
TEST(KinematicKalman, AccelerationErrorIsFarBelowTheFilteredDifference) {
  const double unit = (std::numbers::pi / 2) / 250880.0;
  std::mt19937_64 rng(2);
  std::normal_distribution<double> noise(0.0, 0.02);
  KinematicKalman<1> kf({x2_joint()});
  Butterworth2<1> velocity(40.0), acceleration(20.0);
  const double dt = 0.003, w1 = 2 * std::numbers::pi / 2.4, w2 = 5 * w1;
  double previous = 0.0, kf_sq = 0.0, diff_sq = 0.0, ref_sq = 0.0;
  for (int k = 0; k < 20000; ++k) {
    const double t = k * dt;
    const double q = 0.4 * std::sin(w1 * t) + 0.05 * std::sin(w2 * t);
    const double qd = 0.4 * w1 * std::cos(w1 * t) + 0.05 * w2 * std::cos(w2 * t);
    const double qdd = -0.4 * w1 * w1 * std::sin(w1 * t) - 0.05 * w2 * w2 * std::sin(w2 * t);
    const double zq = std::round(q / unit) * unit, zv = qd + noise(rng);
    kf.step(v1(zq), v1(zv), dt);
    const double v = velocity.step(v1(zv), dt)[0];
    const double a = acceleration.step(v1(k == 0 ? 0.0 : (v - previous) / dt), dt)[0];
    previous = v;
    if (k > 1000) {
      kf_sq += std::pow(kf.acceleration()[0] - qdd, 2);
      diff_sq += std::pow(a - qdd, 2);
      ref_sq += qdd * qdd;
    }
  }
  const double kf_rms = std::sqrt(kf_sq / 19000), diff_rms = std::sqrt(diff_sq / 19000);
  std::printf(
      "acceleration error RMS: Kalman %.3f, filtered difference %.3f rad/s^2 (signal %.2f)\n",
      kf_rms, diff_rms, std::sqrt(ref_sq / 19000));
  EXPECT_LT(kf_rms, diff_rms / 3.0);
  EXPECT_LT(kf_rms, 0.1 * std::sqrt(ref_sq / 19000));
}

TEST(KinematicKalman, AnImpactIsAVelocityStepNotAnAccelerationPulse) {
  for (const bool gated : {true, false}) {
    KinematicChannelNoise n = x2_joint();
    if (!gated) n.impulse_gate = std::numeric_limits<double>::infinity();
    KinematicKalman<1> kf({n});
    const double dt = 0.003;
    double q = 0.0, v = 1.0, peak = 0.0;
    bool flagged = false;
    for (int k = 0; k < 200; ++k) {
      if (k == 100) v = -0.5;  // the landing foot stops: the joint's velocity steps
      q += v * dt;
      kf.step(v1(q), v1(v), dt);
      flagged = flagged || kf.impulse(0);
      if (k >= 100) peak = std::max(peak, std::abs(kf.acceleration()[0]));
      if (k == 100 && gated) {
        EXPECT_TRUE(kf.impulse(0));
        EXPECT_NEAR(kf.velocity()[0], v, 1e-9);
        EXPECT_NEAR(kf.position()[0], q, 1e-12);
      }
    }
    EXPECT_EQ(flagged, gated);
    // Differentiated, a 1.5 rad/s step in one 3 ms tick is 500 rad/s^2.
    if (gated) {
      EXPECT_LT(peak, 1.0);
    } else {
      EXPECT_GT(peak, 50.0);
    }
  }
}

// A sample that arrives late (the engine holds the last one for a tick, then the fresh one
// comes) on a gait-like motion at 100 Hz: the stale tick and the catch-up may be impulses, but
// an impulse must not keep an acceleration that the next ticks then contradict, each one an
// impulse again. Left so, the interaction-torque estimate that skips impulse ticks stays frozen
// for as long as the chain lasts (seen across processes in real time: 0.67 s).
TEST(KinematicKalman, ALateSampleDoesNotStartAChainOfImpulses) {
  const double dt = 0.01, w = 2 * std::numbers::pi / 1.1;
  const auto q_at = [&](double t) { return 0.6 * std::sin(w * t); };
  const auto qd_at = [&](double t) { return 0.6 * w * std::cos(w * t); };
  const auto qdd_at = [&](double t) { return -0.6 * w * w * std::sin(w * t); };
  int worst_chain = 0, late_ticks = 0;
  double worst_error_after = 0.0;
  for (int glitch = 0; glitch < 20; ++glitch) {
    KinematicKalman<1> kf({x2_joint()});
    const int late = 200 + 7 * glitch;  // different phases of the stride
    int chain = 0, longest = 0;
    for (int k = 0; k < 400; ++k) {
      const int sample = k == late ? k - 1 : k;  // the late tick repeats the previous sample
      kf.step(v1(q_at(sample * dt)), v1(qd_at(sample * dt)), dt);
      chain = kf.impulse(0) ? chain + 1 : 0;
      longest = std::max(longest, chain);
      if (k > late + 10)
        worst_error_after =
            std::max(worst_error_after, std::abs(kf.acceleration()[0] - qdd_at(k * dt)));
    }
    worst_chain = std::max(worst_chain, longest);
    late_ticks += 1;
  }
  std::printf(
      "%d late samples: longest chain of impulses %d ticks, worst acceleration error "
      "10 ticks later %.3f rad/s^2\n",
      late_ticks, worst_chain, worst_error_after);
  EXPECT_LE(worst_chain, 2);
  EXPECT_LT(worst_error_after, 1.0);
}

TEST(KinematicKalman, UnmeasuredChannelsArePredictedFromTheirMotion) {
  KinematicChannelNoise n;
  KinematicKalman<2> kf({n, n});
  const double dt = 0.003;
  for (int k = 0; k < 500; ++k) {
    const double t = k * dt;
    kf.step(Eigen::Vector2d(0.5 * t, 0.2), Eigen::Vector2d(0.5, 0.0), dt);
  }
  const double at = 499 * dt;
  for (int k = 1; k <= 100; ++k) {
    kf.step(Eigen::Vector2d(std::nan(""), 0.2), Eigen::Vector2d(std::nan(""), 0.0), dt, 0x2u);
  }
  EXPECT_NEAR(kf.position()[0], 0.5 * (at + 100 * dt), 1e-6);
  EXPECT_NEAR(kf.velocity()[0], 0.5, 1e-6);
  EXPECT_GT(kf.velocity_std(0), 0.0);
  EXPECT_NEAR(kf.position()[1], 0.2, 1e-9);
}

// Ten minutes at 333 Hz with the encoder's 1e-12 rad^2 variance and a jerk density four orders
// of magnitude larger: the covariance stays positive and the estimates finite and bounded.
TEST(KinematicKalman, CovarianceStaysPositiveOverTenMinutes) {
  KinematicChannelNoise n = x2_joint();
  n.jerk_density = 1000.0;
  KinematicKalman<1> kf({n});
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.02);
  const double dt = 0.003, w = 2 * std::numbers::pi / 1.2;
  for (int k = 0; k < 200000; ++k) {
    const double t = k * dt;
    kf.step(v1(0.3 * std::sin(w * t)), v1(0.3 * w * std::cos(w * t) + noise(rng)), dt);
    ASSERT_TRUE(std::isfinite(kf.velocity_std(0)) && kf.velocity_std(0) > 0.0) << k;
    ASSERT_TRUE(std::isfinite(kf.acceleration_std(0)) && kf.acceleration_std(0) > 0.0) << k;
  }
  EXPECT_LT(std::abs(kf.acceleration()[0]), 0.3 * w * w + 20.0);
}

TEST(KinematicKalman, RejectsBadNoiseNamingTheField) {
  KinematicChannelNoise n;
  n.jerk_density = 0.0;
  try {
    KinematicKalman<1> kf({n});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("KinematicKalman.jerk_density"), std::string::npos);
  }
  n = KinematicChannelNoise{};
  n.position = -1.0;
  EXPECT_THROW(KinematicKalman<1>({n}), std::invalid_argument);
  n = KinematicChannelNoise{};
  n.impulse_gate = std::nan("");
  EXPECT_THROW(KinematicKalman<1>({n}), std::invalid_argument);
}

}  // namespace
}  // namespace exodyad::control
