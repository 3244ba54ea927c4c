// Gait state on synthetic foot-force traces with noise, spikes and bouncing heel strikes.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "control/gait_estimator.hpp"

namespace exodyad::control {
namespace {

using model::Contact;
using model::Leg;

constexpr double kDt = 0.003;
constexpr double kStride = 1.2;  // s
constexpr double kDuty = 0.6;    // stance fraction of the stride (Winter: about 60 %)

struct Walk {
  std::vector<double> bounce_starts;  // see force()
  double bounce_length = 0.010;
  double noise = 10.0;  // N, Gaussian
  bool spikes = false;  // one-sample spikes of 150 N in swing, every 37th sample
};

// Left heel strikes at t = k T, right heel strikes at t = (k + 0.5) T. A foot's force over its
// stance is 700 sin(pi tau)^0.5, tau the stance fraction, with the bounces of `walk` (drops to
// 15 N) right after each heel strike.
double foot_force(const Walk& walk, double t_since_strike, bool spike, std::mt19937_64& rng) {
  std::normal_distribution<double> noise(0.0, walk.noise);
  const double stance = kDuty * kStride;
  double f = 0.0;
  if (t_since_strike >= 0 && t_since_strike < stance) {
    f = 700.0 * std::sqrt(std::sin(std::numbers::pi * t_since_strike / stance));
    for (double b : walk.bounce_starts) {
      if (t_since_strike >= b && t_since_strike < b + walk.bounce_length) f = 15.0;
    }
  } else if (walk.spikes && spike) {
    f = 150.0;
  }
  return f + noise(rng);
}

double since_strike(double t, double offset) {
  return std::fmod(t - offset + 10 * kStride, kStride);  // left strikes at 0, right at T/2
}

Contact true_contact(double t) {
  const bool l = since_strike(t, 0.0) < kDuty * kStride;
  const bool r = since_strike(t, 0.5 * kStride) < kDuty * kStride;
  if (l && r) return Contact::DoubleStance;
  if (l) return Contact::LeftStance;
  if (r) return Contact::RightStance;
  return Contact::Flying;
}

struct WalkResult {
  std::vector<double> left_strikes, right_strikes;
  int contact_errors = 0, contact_checked = 0;
  double alpha_left_mid = 1.0, alpha_right_mid = 0.0;  // worst values at mid single stance
};

WalkResult run(const Walk& walk, const GaitConfig& config, double duration, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  GaitEstimator est(config);
  WalkResult out;
  model::GaitState g;
  const double start = 0.25 * kStride;  // left single stance
  int k = 0;
  for (double t = start; t < start + duration; t += kDt, ++k) {
    const bool spike = k % 37 == 36;  // none on the first sample (start-up takes it as is)
    const double force[2] = {foot_force(walk, since_strike(t, 0.0), spike, rng),
                             foot_force(walk, since_strike(t, 0.5 * kStride), spike, rng)};
    est.step(force, kDt, g);
    if (g.heel_strike) {
      (g.heel_strike_leg == Leg::Left ? out.left_strikes : out.right_strikes).push_back(t);
    }
    // Away from transitions: 80 ms after a heel strike covers detection and bounces, 70 ms after
    // toe-off the release debounce (30 ms, restarted by a spike).
    const bool near_transition = [&] {
      for (double off : {0.0, 0.5 * kStride}) {
        const double s = since_strike(t, off);
        if (s < 0.08 || std::abs(s - kDuty * kStride) < 0.07) return true;
        if (kStride - s < 0.01) return true;
      }
      return false;
    }();
    if (!near_transition) {
      ++out.contact_checked;
      if (g.contact != true_contact(t)) ++out.contact_errors;
    }
    const double sl = since_strike(t, 0.0);
    if (std::abs(sl - 0.35 * kStride) < 0.02)
      out.alpha_left_mid = std::min(out.alpha_left_mid, g.stance_factor);
    const double sr = since_strike(t, 0.5 * kStride);
    if (std::abs(sr - 0.35 * kStride) < 0.02)
      out.alpha_right_mid = std::max(out.alpha_right_mid, g.stance_factor);
  }
  return out;
}

// Each heel strike reported once, within [truth, truth + 20 ms], and none elsewhere.
void expect_strikes(const std::vector<double>& got, double offset, double start, double end) {
  std::vector<double> truth;
  for (double t = offset; t < end; t += kStride) {
    if (t > start) truth.push_back(t);
  }
  ASSERT_EQ(got.size(), truth.size());
  for (size_t k = 0; k < got.size(); ++k) {
    EXPECT_GE(got[k], truth[k] - 1e-9);
    EXPECT_LE(got[k], truth[k] + 0.020);
  }
}

// Runs `walk` for `strides` strides and checks every heel strike of both legs.
WalkResult run_and_expect_strikes(const Walk& walk, int strides, std::uint64_t seed) {
  const double duration = strides * kStride;
  const WalkResult r = run(walk, GaitConfig{}, duration, seed);
  const double start = 0.25 * kStride;
  expect_strikes(r.left_strikes, 0.0, start, start + duration);
  expect_strikes(r.right_strikes, 0.5 * kStride, start, start + duration);
  return r;
}

TEST(GaitEstimator, NoisyWalkingGivesPhasesHeelStrikesAndStanceFactor) {
  const WalkResult r = run_and_expect_strikes(Walk{}, 10, 1);
  EXPECT_GT(r.contact_checked, 2000);
  EXPECT_EQ(r.contact_errors, 0);
  EXPECT_GT(r.alpha_left_mid, 0.99);
  EXPECT_LT(r.alpha_right_mid, 0.01);
}

TEST(GaitEstimator, ShortBouncesNeitherDropContactNorCountTwice) {
  Walk walk;
  walk.bounce_starts = {0.015, 0.033, 0.051};  // three 10 ms drops below contact_off
  const WalkResult r = run_and_expect_strikes(walk, 8, 2);
  EXPECT_EQ(r.contact_errors, 0);
}

// A bounce longer than the release debounce drops the contact for a moment; the refractory time
// still keeps it from being a second heel strike.
TEST(GaitEstimator, LongBounceIsNotASecondHeelStrike) {
  Walk walk;
  walk.bounce_starts = {0.015};
  walk.bounce_length = 0.060;
  const WalkResult r = run_and_expect_strikes(walk, 8, 3);
  // Without the refractory time the same trace double counts: the test can fail.
  GaitConfig no_refractory;
  no_refractory.heel_strike_refractory = 0.0;
  const WalkResult bad = run(walk, no_refractory, 8 * kStride, 3);
  EXPECT_GT(bad.left_strikes.size(), r.left_strikes.size());
}

TEST(GaitEstimator, SingleSampleSpikesInSwingAreIgnored) {
  Walk walk;
  walk.spikes = true;
  const WalkResult r = run_and_expect_strikes(walk, 8, 4);
  EXPECT_EQ(r.contact_errors, 0);
  // Without the on-debounce each spike would be a contact (and a heel strike).
  GaitConfig no_debounce;
  no_debounce.on_debounce = 0.0;
  no_debounce.heel_strike_refractory = 0.0;
  EXPECT_GT(run(walk, no_debounce, 8 * kStride, 4).left_strikes.size(), r.left_strikes.size());
}

TEST(GaitEstimator, HysteresisAndFlying) {
  GaitConfig c;
  c.on_debounce = 0.0;
  c.off_debounce = 0.0;
  c.stance_factor_time_constant = 0.0;
  GaitEstimator est(c);
  model::GaitState g;
  auto step = [&](double l, double r) {
    const double f[2] = {l, r};
    est.step(f, kDt, g);
  };
  step(0, 0);
  EXPECT_EQ(g.contact, Contact::Flying);
  EXPECT_EQ(g.stance_factor, 0.5);
  step(99, 0);
  EXPECT_EQ(g.contact, Contact::Flying);  // below contact_on
  step(100, 0);
  EXPECT_EQ(g.contact, Contact::LeftStance);
  EXPECT_TRUE(g.heel_strike);
  EXPECT_EQ(g.heel_strike_leg, Leg::Left);
  EXPECT_EQ(g.stance_factor, 1.0);
  step(61, 0);  // inside the hysteresis band: still in contact
  EXPECT_EQ(g.contact, Contact::LeftStance);
  EXPECT_FALSE(g.heel_strike);
  step(300, 100);
  EXPECT_EQ(g.contact, Contact::DoubleStance);
  EXPECT_NEAR(g.stance_factor, 0.75, 1e-15);  // the left share of the load
  EXPECT_TRUE(g.heel_strike);
  EXPECT_EQ(g.heel_strike_leg, Leg::Right);
  step(60, 400);
  EXPECT_EQ(g.contact, Contact::RightStance);
  EXPECT_EQ(g.stance_factor, 0.0);
  step(0, 0);
  EXPECT_EQ(g.contact, Contact::Flying);
  EXPECT_EQ(g.stance_factor, 0.0);  // held while flying
  const double nan_force[2] = {std::nan(""), 500.0};
  est.step(nan_force, kDt, g);
  EXPECT_EQ(g.contact, Contact::RightStance);  // NaN changes nothing for its leg
}

TEST(GaitEstimator, StartsWithoutAHeelStrike) {
  GaitEstimator est(GaitConfig{});
  model::GaitState g;
  const double f[2] = {500.0, 400.0};
  est.step(f, kDt, g);
  EXPECT_FALSE(g.heel_strike);
  EXPECT_EQ(g.contact, Contact::DoubleStance);
  EXPECT_NEAR(g.stance_factor, 500.0 / 900.0, 1e-15);
}

TEST(GaitEstimator, RejectsBadConfig) {
  GaitConfig c;
  c.contact_off = c.contact_on;
  try {
    GaitEstimator est(c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("GaitConfig.contact_off"), std::string::npos);
  }
  c = GaitConfig{};
  c.off_debounce = -1;
  EXPECT_THROW(GaitEstimator{c}, std::invalid_argument);
}

}  // namespace
}  // namespace exodyad::control
