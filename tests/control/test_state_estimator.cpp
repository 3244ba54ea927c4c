// Estimation with the X2 model: the interaction torque from the link dynamics, the model chosen
// by the gait state, bad samples.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "control/state_estimator.hpp"
#include "plant.hpp"

namespace exodyad::control {
namespace {

constexpr double kDt = 0.003;

class StateEstimation : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    model::ModelParameters params;
    params.rotor_inertia = testing::kRotorInertia;
    model_ = model::ExoModel::load(testing::x2_urdf(), params).release();
  }
  static void TearDownTestSuite() {
    delete model_;
    model_ = nullptr;
  }
  static const model::ExoModel* model_;
};
const model::ExoModel* StateEstimation::model_ = nullptr;

ExoMeasurement at_rest(const Vec5& q, const Vec4& strain) {
  ExoMeasurement m;
  m.q_joint = q.tail<4>();
  m.tau_strain = strain;
  m.imu_orientation = Eigen::Quaterniond(Eigen::AngleAxisd(q[0], Eigen::Vector3d::UnitY()));
  return m;
}

// Hanging at rest with the drives holding the legs against gravity: the interaction is the
// backpack's gravity torque about the hip axis (nobody but the user holds the pitch) and nothing
// at the joints. Expected values from the model's own g, by hand: tau_int = g - S' g_joints.
TEST_F(StateEstimation, HangingAtRestSeesOnlyTheBackpackWeight) {
  const Vec5 q(0.1, 0.4, 0.6, -0.2, 0.3);
  model::ModelData data(*model_);
  model::Dynamics dyn;
  model::compute_dynamics(*model_, data, model::Support::Hanging, q, Vec5::Zero(), dyn);
  StateEstimator est(*model_, EstimatorConfig{});
  ExoState s;
  for (int k = 0; k < 200; ++k) est.step(at_rest(q, dyn.g.tail<4>()), kDt, s);
  ASSERT_TRUE(s.valid);
  EXPECT_EQ(s.gait.contact, model::Contact::Flying);
  EXPECT_NEAR(s.q[0], 0.1, 1e-12);
  EXPECT_NEAR(s.tau_int[0], dyn.g[0], 1e-9);
  EXPECT_LT(s.tau_int.tail<4>().cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT(s.qdd.cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_TRUE(s.dynamics.M.isApprox(dyn.M));
}

TEST_F(StateEstimation, StanceUsesTheBlendedModelAndFlyingTheHangingOne) {
  const Vec5 q(0.05, 0.3, 0.2, -0.1, 0.4);
  model::ModelData data(*model_);
  model::Dynamics left, hanging;
  model::compute_dynamics(*model_, data, model::Support::LeftStance, q, Vec5::Zero(), left);
  model::compute_dynamics(*model_, data, model::Support::Hanging, q, Vec5::Zero(), hanging);
  StateEstimator est(*model_, EstimatorConfig{});
  ExoState s;
  ExoMeasurement m = at_rest(q, Vec4::Zero());
  m.foot_force[0] = 600.0;
  est.step(m, kDt, s);
  EXPECT_EQ(s.gait.contact, model::Contact::LeftStance);
  EXPECT_TRUE(s.dynamics.g.isApprox(left.g, 1e-12));
  m.foot_force[0] = 0.0;
  for (int k = 0; k < 20; ++k) est.step(m, kDt, s);  // past the release debounce
  EXPECT_EQ(s.gait.contact, model::Contact::Flying);
  EXPECT_TRUE(s.dynamics.g.isApprox(hanging.g, 1e-12));

  EstimatorConfig blended;
  blended.flying_model = FlyingModel::kBlended;
  StateEstimator est2(*model_, blended);
  m.foot_force[0] = 600.0;
  est2.step(m, kDt, s);
  m.foot_force[0] = 0.0;
  for (int k = 0; k < 20; ++k) est2.step(m, kDt, s);
  EXPECT_EQ(s.gait.contact, model::Contact::Flying);
  EXPECT_TRUE(s.dynamics.g.isApprox(left.g, 1e-12));  // the last stance factor (1) is kept
}

// Open loop: the plant driven by a varying motor torque and a user PD; without sensor noise the
// estimate must be the true interaction torque through the estimator's own filters (filtered
// difference: velocity low-pass, then the interaction low-pass; Kalman: the interaction low-pass,
// its kinematics being lag-free for such slow motion), in the air and in stance.
TEST_F(StateEstimation, EstimateIsTheFilteredTrueInteractionTorque) {
  for (const auto method : {KinematicsMethod::kFilteredDifference, KinematicsMethod::kKalman}) {
    for (const bool hanging : {true, false}) {
      testing::Plant plant(*model_, 3);
      plant.noise_scale = 0.0;
      plant.hanging = hanging;
      plant.alpha = 1.0;
      plant.foot_force[0] = hanging ? 0.0 : 600.0;
      plant.q = Vec5(0.05, 0.4, 0.5, -0.1, 0.3);
      EstimatorConfig config;
      config.kinematics = method;
      StateEstimator est(*model_, config);
      const bool kalman = method == KinematicsMethod::kKalman;
      Butterworth2<5> velocity_filter(config.velocity_cutoff_hz);
      Butterworth2<5> interaction_filter(config.interaction_cutoff_hz);
      testing::UserGains user;
      const Vec5 q_ref = plant.q;
      ExoState s;
      double err_sq = 0.0, ref_sq = 0.0;
      for (int k = 0; k < 2000; ++k) {
        const double t = k * kDt;
        const Vec4 command(20 * std::sin(3 * t), 10 * std::sin(5 * t + 1), 15 * std::cos(2 * t),
                           8 * std::sin(7 * t));
        plant.advance(command, q_ref, Vec5::Zero(), user, Vec5::Zero(), kDt);
        est.step(plant.measure(), kDt, s);
        const Vec5 filtered = interaction_filter.step(
            kalman ? plant.tau_user : Vec5(velocity_filter.step(plant.tau_user, kDt)), kDt);
        if (k > 300) {
          err_sq += (s.tau_int - filtered).tail<4>().squaredNorm();
          ref_sq += filtered.tail<4>().squaredNorm();
        }
      }
      const double rel = std::sqrt(err_sq / ref_sq);
      std::printf("%s, %s: joint estimate error %.2f %% of the filtered interaction torque\n",
                  kalman ? "Kalman" : "filtered difference", hanging ? "hanging" : "stance",
                  100 * rel);
      EXPECT_LT(rel, 0.05);
    }
  }
}

// The X2's sensors (the encoder at its resolution, 1.8e-6 rad std; drive velocity 0.02 rad/s,
// strain 0.3 Nm, IMU 1e-3 rad, gyro 0.01 rad/s) on a wearer with a body, legs moving in the air
// under a varying command: the Kalman method's acceleration and interaction torque against the
// truth, beside the filtered difference's.
TEST_F(StateEstimation, KalmanIsCloserToTheTruthThanTheFilteredDifferenceWithNoise) {
  const auto worn = model::ExoModel::load(testing::x2_urdf(), testing::user_body_parameters());
  double acc_sq[2] = {0, 0}, tau_sq[2] = {0, 0}, ref_sq = 0;
  for (const auto method : {KinematicsMethod::kFilteredDifference, KinematicsMethod::kKalman}) {
    const int i = method == KinematicsMethod::kKalman ? 1 : 0;
    testing::Plant plant(*model_, *worn, 4);
    plant.hanging = true;
    plant.q = Vec5(0.0, 0.4, 0.5, -0.1, 0.3);
    plant.sensor_noise.position = 1.8e-6;
    EstimatorConfig config;
    config.kinematics = method;
    config.pitch_noise.position = plant.sensor_noise.pitch;
    StateEstimator est(*model_, config);
    testing::UserGains user;
    ExoState s;
    for (int k = 0; k < 4000; ++k) {
      const double t = k * kDt;
      const Vec4 command(15 * std::sin(3 * t), 8 * std::sin(5 * t + 1), 12 * std::cos(2 * t),
                         6 * std::sin(7 * t));
      const Vec5 q_ref(0.0, 0.4 + 0.3 * std::sin(2.6 * t), 0.5, -0.1 + 0.3 * std::cos(2.6 * t),
                       0.3);
      plant.advance(command, q_ref, Vec5::Zero(), user, Vec5::Zero(), kDt);
      est.step(plant.measure(), kDt, s);
      if (k > 500) {
        acc_sq[i] += (s.qdd - plant.qdd).tail<4>().squaredNorm();
        tau_sq[i] += (s.tau_int - plant.tau_user).tail<4>().squaredNorm();
        if (i == 1) ref_sq += plant.tau_user.tail<4>().squaredNorm();
      }
    }
  }
  std::printf(
      "with noise, RMS error over the joints: acceleration %.2f (Kalman) vs %.2f rad/s^2, "
      "interaction torque %.2f vs %.2f Nm (signal %.2f Nm)\n",
      std::sqrt(acc_sq[1] / 3499 / 4), std::sqrt(acc_sq[0] / 3499 / 4),
      std::sqrt(tau_sq[1] / 3499 / 4), std::sqrt(tau_sq[0] / 3499 / 4),
      std::sqrt(ref_sq / 3499 / 4));
  EXPECT_LT(acc_sq[1], 0.25 * acc_sq[0]);  // half the RMS
  EXPECT_LT(tau_sq[1], 0.25 * tau_sq[0]);
}

TEST_F(StateEstimation, BadSamplesAreFlaggedAndDoNotPoisonTheFilters) {
  const Vec5 q(0.1, 0.4, 0.6, -0.2, 0.3);
  StateEstimator est(*model_, EstimatorConfig{});
  ExoState s;
  ExoMeasurement m = at_rest(q, Vec4::Zero());
  for (int k = 0; k < 10; ++k) est.step(m, kDt, s);
  const Vec5 before = s.tau_int;
  ExoMeasurement bad = m;
  bad.qd_joint[2] = std::nan("");
  est.step(bad, kDt, s);
  EXPECT_FALSE(s.valid);
  EXPECT_TRUE(s.tau_int.isApprox(before));
  est.step(m, kDt, s);
  EXPECT_TRUE(s.valid);
  EXPECT_TRUE(s.tau_int.allFinite());
  ExoMeasurement bad_imu = m;
  bad_imu.imu_orientation = Eigen::Quaterniond(0, 0, 0, 0);
  est.step(bad_imu, kDt, s);
  EXPECT_TRUE(s.valid);
  EXPECT_FALSE(s.imu_valid);
  EXPECT_NEAR(s.q[0], 0.1, 1e-12);  // the last good pitch
  est.step(m, -1.0, s);
  EXPECT_FALSE(s.valid);
}

// A lost sample (a PDO missing for a tick) is skipped, and the next step spans both periods:
// joints turning at a constant 1 rad/s keep an acceleration estimate near zero across it. Were
// the next step taken as one period, the encoder's two periods of travel would read as an
// acceleration of about qd / dt = 333 rad/s^2 (what a saturated knee gauge once caused).
TEST_F(StateEstimation, ALostSampleIsSpannedByTheNextStep) {
  const double v = 1.0;
  StateEstimator est(*model_, EstimatorConfig{});
  ExoState s;
  double worst_after = 0.0;
  for (int k = 0; k < 400; ++k) {
    const double t = k * kDt;
    ExoMeasurement m =
        at_rest(Vec5(0.0, 0.1 + v * t, 0.3 + v * t, -0.1 + v * t, 0.2 + v * t), Vec4::Zero());
    m.qd_joint = Vec4::Constant(v);
    if (k == 300) m.q_joint[1] = std::nan("");  // the lost sample
    est.step(m, kDt, s);
    if (k > 300 && k <= 310)
      worst_after = std::max(worst_after, s.qdd.tail<4>().cwiseAbs().maxCoeff());
  }
  // The true acceleration is zero; 1 rad/s^2 is well under what a wrongly timed step leaves even
  // after the filter's impact gate (a sizeable part of qd / dt).
  EXPECT_LT(worst_after, 1.0) << "worst |qdd| after the lost sample " << worst_after;
}

// A drive velocity far noisier than the estimator is told (5 rad/s instead of 0.02): nearly
// every tick is an impulse. The interaction estimate may be held through an impact's ticks but
// not longer than impulse_hold_max; after that it follows the measurements again (WECC must not
// run on a frozen interaction torque). A held tick repeats the last acceleration exactly.
TEST_F(StateEstimation, ImpulsesThatGoOnHoldTheEstimateOnlyForTheBound) {
  // The longest run of held ticks with a given bound (a second of bound: no bound at all here).
  const auto longest_hold = [&](double hold_max) {
    testing::Plant plant(*model_, 5);
    plant.noise_scale = 0.0;
    plant.hanging = true;
    plant.q = Vec5(0.05, 0.4, 0.5, -0.1, 0.3);
    EstimatorConfig config;
    config.impulse_hold_max = hold_max;
    StateEstimator est(*model_, config);
    std::mt19937_64 rng(7);
    std::normal_distribution<double> velocity_noise(0.0, 5.0);
    testing::UserGains user;
    const Vec5 q_ref = plant.q;
    ExoState s;
    Vec5 previous_qdd = Vec5::Constant(std::nan(""));
    int run = 0, longest = 0;
    for (int k = 0; k < 2000; ++k) {
      const double t = k * kDt;
      const Vec4 command(20 * std::sin(3 * t), 10 * std::sin(5 * t + 1), 15 * std::cos(2 * t),
                         8 * std::sin(7 * t));
      plant.advance(command, q_ref, Vec5::Zero(), user, Vec5::Zero(), kDt);
      ExoMeasurement m = plant.measure();
      for (int j = 0; j < 4; ++j) m.qd_joint[j] += velocity_noise(rng);
      est.step(m, kDt, s);
      run = s.qdd == previous_qdd ? run + 1 : 0;
      longest = std::max(longest, run);
      previous_qdd = s.qdd;
    }
    return longest;
  };
  const double hold_max = EstimatorConfig{}.impulse_hold_max;
  const int bound = static_cast<int>(hold_max / kDt + 1e-9);
  const int bounded = longest_hold(hold_max), unbounded = longest_hold(1.0);
  std::printf("longest hold: %d ticks with the %g s bound (%d ticks), %d with 1 s\n", bounded,
              hold_max, bound, unbounded);
  EXPECT_GE(bounded, 2);  // the impulses are there and are held
  EXPECT_LE(bounded, bound);
  EXPECT_GT(unbounded, 10 * bound);  // what the bound prevents
}

TEST_F(StateEstimation, RejectsBadConfigNamingTheField) {
  EstimatorConfig c;
  c.velocity_cutoff_hz = 0.0;
  try {
    StateEstimator est(*model_, c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("EstimatorConfig.velocity_cutoff_hz"), std::string::npos);
  }
  c = EstimatorConfig{};
  c.imu.backpack_in_imu = Eigen::Quaterniond(2, 0, 0, 0);
  EXPECT_THROW(StateEstimator(*model_, c), std::invalid_argument);
  c = EstimatorConfig{};
  c.gait.contact_off = 500.0;
  EXPECT_THROW(StateEstimator(*model_, c), std::invalid_argument);
}

}  // namespace
}  // namespace exodyad::control
