// Signal conditioning: filters, backpack pitch from the IMU, friction feed-forward.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "control/filters.hpp"
#include "control/friction.hpp"
#include "control/imu.hpp"

namespace exodyad::control {
namespace {

constexpr double kPi = std::numbers::pi;
using Vec4 = Eigen::Vector4d;

// Steady-state amplitude of a filter driven by a sine (after the transient has decayed).
double sine_gain(double cutoff_hz, double freq_hz, double dt) {
  Butterworth2<1> f(cutoff_hz);
  Eigen::Matrix<double, 1, 1> x;
  double peak = 0.0;
  const int n = static_cast<int>(40.0 / freq_hz / dt);
  for (int k = 0; k < n; ++k) {
    x[0] = std::sin(2 * kPi * freq_hz * k * dt);
    const double y = f.step(x, dt)[0];
    if (k > n / 2) peak = std::max(peak, std::abs(y));
  }
  return peak;
}

// Pre-warped bilinear Butterworth: exactly -3 dB at the cut-off, and the analog prototype's
// |H| = 1 / sqrt(1 + (w_a / w_c)^4) at the warped frequency w_a = tan(pi f dt) / tan(pi fc dt).
TEST(Butterworth2, MagnitudeMatchesTheWarpedPrototype) {
  const double dt = 1.0 / 333.0;
  EXPECT_NEAR(sine_gain(20.0, 20.0, dt), 1.0 / std::sqrt(2.0), 2e-3);
  for (double f : {2.0, 10.0, 40.0, 80.0}) {
    const double ratio = std::tan(kPi * f * dt) / std::tan(kPi * 20.0 * dt);
    EXPECT_NEAR(sine_gain(20.0, f, dt), 1.0 / std::sqrt(1.0 + std::pow(ratio, 4)), 3e-3) << f;
  }
}

TEST(Butterworth2, StartsAtTheFirstSampleAndHasUnityDcGain) {
  Butterworth2<2> f(10.0);
  const Eigen::Vector2d x(3.0, -1.5);
  for (int k = 0; k < 5; ++k) EXPECT_TRUE(f.step(x, 0.003).isApprox(x, 1e-14));
  f.reset();
  const Eigen::Vector2d x2(-7.0, 0.25);
  EXPECT_TRUE(f.step(x2, 0.003).isApprox(x2, 1e-14));
}

TEST(Butterworth2, CutoffAboveNyquistIsClampedNotUnstable) {
  Butterworth2<1> f(1000.0);  // at dt = 3 ms Nyquist is 166 Hz
  Eigen::Matrix<double, 1, 1> x;
  for (int k = 0; k < 1000; ++k) {
    x[0] = (k % 2) ? 1.0 : -1.0;
    ASSERT_LT(std::abs(f.step(x, 0.003)[0]), 2.0);
  }
}

TEST(Butterworth2, RejectsBadCutoff) {
  EXPECT_THROW(Butterworth2<1>(0.0), std::invalid_argument);
  EXPECT_THROW(Butterworth2<1>(-5.0), std::invalid_argument);
  EXPECT_THROW(Butterworth2<1>(std::nan("")), std::invalid_argument);
}

TEST(FirstOrderLowPass, StepResponseIsExponential) {
  FirstOrderLowPass<1> f(0.05);
  Eigen::Matrix<double, 1, 1> x;
  x[0] = 0.0;
  f.step(x, 0.001);
  x[0] = 1.0;
  double y = 0.0;
  for (int k = 1; k <= 100; ++k) y = f.step(x, 0.001)[0];
  EXPECT_NEAR(y, 1.0 - std::exp(-0.1 / 0.05), 1e-12);
  EXPECT_THROW(FirstOrderLowPass<1>(-1.0), std::invalid_argument);
}

// World frame x forward, y left, z up; leaning forward by theta is a rotation by +theta about y.
Eigen::Quaterniond lean(double theta, double yaw = 0.0) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitY()));
}

TEST(BackpackPitch, ForwardLeanIsPositiveAndIndependentOfHeading) {
  const ImuMounting mount;
  for (double yaw : {0.0, 1.0, -2.5, kPi}) {
    const BackpackPitch p = backpack_pitch(mount, lean(0.3, yaw), Eigen::Vector3d(0, 0.7, 0));
    ASSERT_TRUE(p.valid);
    EXPECT_NEAR(p.pitch, 0.3, 1e-12) << yaw;
    EXPECT_NEAR(p.rate, 0.7, 1e-15);
  }
  EXPECT_NEAR(backpack_pitch(mount, lean(-0.2), Eigen::Vector3d::Zero()).pitch, -0.2, 1e-12);
}

TEST(BackpackPitch, MountingRotationAndOffsetAreApplied) {
  // The IMU is mounted with its x axis pointing left and its y axis backward (a 90 deg turn
  // about z): backpack_in_imu maps backpack axes into IMU axes.
  ImuMounting mount;
  const Eigen::Quaterniond imu_in_backpack(Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()));
  mount.backpack_in_imu = imu_in_backpack.conjugate();
  mount.pitch_offset = 0.05;
  const Eigen::Quaterniond world_from_imu = lean(0.4) * imu_in_backpack;
  // A pitch rate of 0.9 rad/s about the backpack's y axis, as the IMU sees it (about its x).
  const Eigen::Vector3d gyro_imu = imu_in_backpack.conjugate() * Eigen::Vector3d(0, 0.9, 0);
  EXPECT_NEAR(gyro_imu.x(), 0.9, 1e-15);
  const BackpackPitch p = backpack_pitch(mount, world_from_imu, gyro_imu);
  ASSERT_TRUE(p.valid);
  EXPECT_NEAR(p.pitch, 0.35, 1e-12);
  EXPECT_NEAR(p.rate, 0.9, 1e-12);
}

TEST(BackpackPitch, BadSamplesAreInvalid) {
  const ImuMounting mount;
  EXPECT_FALSE(
      backpack_pitch(mount, Eigen::Quaterniond(0, 0, 0, 0), Eigen::Vector3d::Zero()).valid);
  EXPECT_FALSE(
      backpack_pitch(mount, Eigen::Quaterniond(std::nan(""), 0, 0, 0), Eigen::Vector3d::Zero())
          .valid);
  EXPECT_FALSE(backpack_pitch(mount, lean(0.1), Eigen::Vector3d(0, std::nan(""), 0)).valid);
  // Lying on the side: the left axis points up, the sagittal plane is undefined.
  const Eigen::Quaterniond side(Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitX()));
  EXPECT_FALSE(backpack_pitch(mount, side, Eigen::Vector3d::Zero()).valid);
}

TEST(Friction, SignFromMotionAboveThresholdAndFromIntentBelow) {
  FrictionConfig c;  // CORC's values, the defaults
  c.intent_deadband = 0.0;
  const Vec4 qd(0.5, -0.5, 0.01, -0.01);    // 0.01 rad/s < 1 deg/s
  const Vec4 intent(-3.0, 3.0, 2.0, -2.0);  // the first two disagree with the motion
  const Vec4 f = friction_feedforward(c, qd, intent);
  EXPECT_NEAR(f[0], 4.58 + 5.01 * 0.5, 1e-12);
  EXPECT_NEAR(f[1], -4.67 - 3.26 * 0.5, 1e-12);
  EXPECT_NEAR(f[2], 3.25 + 4.30 * 0.01, 1e-12);
  EXPECT_NEAR(f[3], -5.16 - 4.45 * 0.01, 1e-12);
}

TEST(Friction, IntentRampsOverTheDeadbandAndScaleApplies) {
  FrictionConfig c;
  c.intent_deadband = 1.0;
  c.scale = 0.5;
  const Vec4 f = friction_feedforward(c, Vec4::Zero(), Vec4(0.25, -0.5, 0.0, 5.0));
  EXPECT_NEAR(f[0], 0.5 * 4.58 * 0.5, 1e-12);
  EXPECT_NEAR(f[1], -0.5 * 4.67, 1e-12);
  EXPECT_EQ(f[2], 0.0);
  EXPECT_NEAR(f[3], 0.5 * 5.16, 1e-12);
}

TEST(Friction, RejectsBadConfig) {
  FrictionConfig c;
  c.coulomb[2] = -1;
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = FrictionConfig{};
  c.scale = 1.5;
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = FrictionConfig{};
  c.velocity_threshold = 0;
  try {
    c.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("velocity_threshold"), std::string::npos);
  }
}

}  // namespace
}  // namespace exodyad::control
