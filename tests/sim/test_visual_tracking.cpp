// The simulated user who receives the paper's visual feedback tracks it: the
// displayed reference (the shipped normative ankle path scaled +35 % horizontally and +20 %
// vertically about its centre, left leg only, as display::make_display_reference makes it for
// the page) goes to the walker's visual-reference hook with the human-like gain, time constant
// and delay of sim::VisualReference's defaults (walker.hpp says why those). The leader becomes
// asymmetric (left vs right peak flexion, the left ankle's excursion toward the displayed one),
// and in the paper's unidirectional trial (joint space, K 100 Nm/rad, C 10 Nm s/rad, B follows
// A) so does the follower, who sees nothing. The numbers are printed for the report.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>

#include "coupled_pair.hpp"
#include "coupling/coupling.hpp"
#include "display/feedback.hpp"
#include "gait_metrics.hpp"
#include "sim_fixture.hpp"

namespace exodyad::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kDt = 0.003;

// What the binding of the display to a simulated run does: the page's points (uniform in the
// leg's phase) become the walker's samples.
VisualReference visual_reference(const display::DisplayReference& shown) {
  EXPECT_EQ(shown.points.size(), static_cast<std::size_t>(VisualReference::kSamples));
  VisualReference v;
  v.leg = shown.leg;
  for (int i = 0; i < VisualReference::kSamples; ++i) v.ankle[i] = shown.points[i];
  return v;
}

std::shared_ptr<const display::DisplayReference> paper_reference(const Vec2& scale = {1.35, 1.20}) {
  const auto recorded = display::ReferenceTrajectory::load(
      std::filesystem::path(EXODYAD_SOURCE_DIR) / "hw/reference/normative-ankle.csv");
  return display::make_display_reference(recorded, model::Leg::Left, scale,
                                         VisualReference::kSamples);
}

struct Asymmetry {
  double hip = 0, knee = 0;          // rad, left minus right peak flexion of the mean cycles
  double ankle_x_range[2] = {0, 0};  // m, fore-aft excursion of each ankle's mean path
  int strides = 0;
};

// Peak flexion and ankle excursion of each leg's mean cycle (own heel strikes), after `skip`
// strides. The ankle from the closed-form two-link leg (thigh = hip - pitch,
// shank = thigh - knee), with the X2's segment lengths.
Asymmetry asymmetry(const testing::Recording& r, int skip) {
  Asymmetry a;
  testing::MeanCycle m[2];
  for (int leg = 0; leg < 2; ++leg) {
    m[leg] = testing::mean_cycle(r, leg, r.strikes[leg], skip);
    double lo = 1e9, hi = -1e9;
    for (int i = 0; i < testing::kCyclePoints; ++i) {
      const double x =
          0.39 * std::sin(m[leg].hip[i]) + 0.40 * std::sin(m[leg].hip[i] - m[leg].knee[i]);
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
    a.ankle_x_range[leg] = hi - lo;
  }
  const auto peak = [](const std::array<double, testing::kCyclePoints>& v) {
    return *std::max_element(v.begin(), v.end());
  };
  a.hip = peak(m[0].hip) - peak(m[1].hip);
  a.knee = peak(m[0].knee) - peak(m[1].knee);
  a.strides = std::min(m[0].strides, m[1].strides);
  return a;
}

void print(const char* name, const Asymmetry& a) {
  std::printf(
      "%s: left - right peak flexion hip %.1f deg, knee %.1f deg; ankle fore-aft "
      "excursion L %.3f m, R %.3f m (%d strides)\n",
      name, a.hip / kDeg, a.knee / kDeg, a.ankle_x_range[0], a.ankle_x_range[1], a.strides);
}

// The shipped reference's own fore-aft excursion (what the user walks without feedback).
double normative_x_range() {
  const auto r = display::ReferenceTrajectory::load(std::filesystem::path(EXODYAD_SOURCE_DIR) /
                                                    "hw/reference/normative-ankle.csv");
  double lo = 1e9, hi = -1e9;
  for (const auto& s : r.samples()) {
    lo = std::min(lo, s.ankle.x());
    hi = std::max(hi, s.ankle.x());
  }
  return hi - lo;
}

// User A alone in a transparent exo for `seconds`, with the reference of `scale` or none.
testing::Recording walk_alone(std::optional<Vec2> scale, double seconds) {
  testing::TransparentWalker a(testing::default_config(41), paper_user_a());
  if (scale) a.exo.walker().set_visual_reference(visual_reference(*paper_reference(*scale)));
  testing::Recording r;
  for (int i = 0; i < static_cast<int>(seconds / kDt); ++i) {
    a.step();
    r.record(a.exo.truth());
  }
  return r;
}

// Skip the strides while the user takes the display over (three time constants).
int strides_to_skip() {
  const VisualReference v;
  return static_cast<int>(std::ceil((3 * v.time_constant + v.delay) / paper_user_a().stride_time));
}

TEST(VisualTracking, TakesTheDisplayOverAfterTheDelayWithTheTimeConstant) {
  testing::TransparentWalker a(testing::default_config(42), paper_user_a());
  const VisualReference v = visual_reference(*paper_reference());
  a.exo.walker().set_visual_reference(v);
  // Nothing during the visuomotor delay, then first order toward the gain: 1 - 1/e of it one
  // time constant later.
  const int delay_steps = static_cast<int>(std::floor(v.delay / kDt)) - 1;
  for (int i = 0; i < delay_steps; ++i) a.step();
  EXPECT_EQ(a.exo.walker().visual_weight(), 0.0);
  const int steps = static_cast<int>(std::round((v.delay + v.time_constant) / kDt));
  for (int i = delay_steps; i < steps; ++i) a.step();
  EXPECT_NEAR(a.exo.walker().visual_weight(), v.gain * (1 - std::exp(-1.0)), 0.01);
  // Human-like: a few strides, a visuomotor delay of a few hundred milliseconds.
  const double strides = v.time_constant / paper_user_a().stride_time;
  EXPECT_GE(strides, 2.0);
  EXPECT_LE(strides, 5.0);
  EXPECT_GE(v.delay, 0.15);
  EXPECT_LE(v.delay, 0.3);
  EXPECT_GT(v.gain, 0.5);
  EXPECT_LE(v.gain, 1.0);
  // Cleared: the weight decays.
  a.exo.walker().clear_visual_reference();
  const double before = a.exo.walker().visual_weight();
  for (int i = 0; i < steps; ++i) a.step();
  EXPECT_LT(a.exo.walker().visual_weight(), 0.5 * before);
}

TEST(VisualTracking, TrackingTheUnscaledPathKeepsTheGaitSymmetric) {
  // The displayed path is the user's own (his pattern is the normative one): tracking it, delay
  // and all, must not make an asymmetry of its own.
  const int skip = strides_to_skip();
  const Asymmetry none = asymmetry(walk_alone(std::nullopt, 60), skip);
  const Asymmetry own = asymmetry(walk_alone(Vec2(1, 1), 60), skip);
  print("A without feedback", none);
  print("A tracking the unscaled reference", own);
  // The simulated user's own small asymmetry (motor noise, the trunk's balance) stays as it is.
  EXPECT_LT(std::abs(none.hip), 2 * kDeg);
  EXPECT_LT(std::abs(none.knee), 4 * kDeg);
  EXPECT_NEAR(own.hip, none.hip, 1 * kDeg);
  EXPECT_NEAR(own.knee, none.knee, 1 * kDeg);
  EXPECT_NEAR(own.ankle_x_range[0], own.ankle_x_range[1], 0.05 * normative_x_range());
}

TEST(VisualTracking, LeaderBecomesAsymmetricTrackingTheScaledReference) {
  const int skip = strides_to_skip();
  const Asymmetry none = asymmetry(walk_alone(std::nullopt, 60), skip);
  const Asymmetry seen = asymmetry(walk_alone(Vec2(1.35, 1.20), 60), skip);
  print("A tracking the scaled left-ankle reference", seen);
  ASSERT_GE(seen.strides, 4);
  // The left leg flexes more than the right: the longer, higher ankle loop asks for more hip
  // flexion at heel strike and more knee flexion in swing (two-link inverse kinematics of the
  // displayed path: about +5 deg at the hip, +1..3 deg at the knee).
  EXPECT_GT(seen.hip - none.hip, 3 * kDeg);
  EXPECT_GT(seen.knee - none.knee, 2 * kDeg);
  // The left ankle's fore-aft excursion moves from the normative one toward the displayed
  // +35 %; the right one stays.
  const double x = normative_x_range();
  const double reached = (seen.ankle_x_range[0] - none.ankle_x_range[0]) / (0.35 * x);
  std::printf("left ankle excursion: %.2f of the displayed change reached\n", reached);
  EXPECT_GT(reached, 0.6);
  EXPECT_LT(reached, 1.2);
  EXPECT_NEAR(seen.ankle_x_range[1], none.ankle_x_range[1], 0.05 * x);
}

struct Dyad {
  Asymmetry leader, follower;
};

// The paper's unidirectional condition when k > 0: A sees the scaled left-ankle reference and
// feels nothing; B sees nothing and follows A through the joint-space coupling. k = 0: the same
// pair uncoupled.
Dyad unidirectional_trial(double k, double c) {
  testing::TransparentWalker a(testing::default_config(31), paper_user_a());
  testing::TransparentWalker b(testing::default_config(32, 0.3), paper_user_b());
  a.exo.walker().set_visual_reference(visual_reference(*paper_reference()));
  coupling::Coupling coupling;
  coupling::CouplingSettings s;
  s.space = k > 0 ? coupling::Space::Joint : coupling::Space::None;
  s.direction = coupling::Direction::BFollowsA;
  s.gains.joint.K = Vec4::Constant(k);
  s.gains.joint.C = Vec4::Constant(c);
  coupling.set_target(s);
  testing::Recording ra, rb;
  testing::run_coupled_pair(a, b, coupling, 60.0, kDt, ra, rb);
  const int skip = strides_to_skip();
  return {asymmetry(ra, skip), asymmetry(rb, skip)};
}

TEST(VisualTracking, UnidirectionalTrialMakesTheFollowerAsymmetricToo) {
  const Dyad nc = unidirectional_trial(0, 0);
  const Dyad uni = unidirectional_trial(100, 10);
  print("uncoupled: leader A", nc.leader);
  print("uncoupled: B", nc.follower);
  print("unidirectional K=100 C=10: leader A", uni.leader);
  print("unidirectional K=100 C=10: follower B", uni.follower);
  EXPECT_GT(uni.leader.hip, 3 * kDeg);
  // Uncoupled, B has no reason to be asymmetric; following A he is, the same way round
  // (the paper: about 15 deg hip and 30 deg knee for B, 15 and 36 for A).
  EXPECT_LT(std::abs(nc.follower.hip), 2 * kDeg);
  EXPECT_LT(std::abs(nc.follower.knee), 2.5 * kDeg);
  EXPECT_GT(uni.follower.hip, 2.5 * kDeg);
  EXPECT_GT(uni.follower.knee, 2.5 * kDeg);
  EXPECT_GT(uni.follower.ankle_x_range[0], uni.follower.ankle_x_range[1]);
}

// The shown path reaches the user through the plant's mailbox: from the next control period on,
// never in between; a producer faster than the plant loses the oldest messages, counted, never
// the newest; a path the walker would refuse is refused when it is shown, not in the plant.
TEST(VisualTracking, AShownPathReachesTheUserAtThePlantsNextPeriodThroughItsMailbox) {
  testing::TransparentWalker a(testing::default_config(42), paper_user_a());
  VisualReference v = visual_reference(*paper_reference());
  v.delay = 0;  // the weight moves in the first period that has the path
  a.exo.show_visual_reference(v);
  EXPECT_EQ(a.exo.walker().visual_weight(), 0.0) << "taken before the plant's period";
  a.step();
  const double shown = a.exo.walker().visual_weight();
  EXPECT_GT(shown, 0.0);
  EXPECT_EQ(a.exo.visual_references_dropped(), 0u);

  // Full: the newest (a clear, last) is kept and the oldest show is dropped.
  for (int i = 0; i < VisualMailbox::kCapacity; ++i) a.exo.show_visual_reference(v);
  a.exo.clear_visual_reference();
  EXPECT_EQ(a.exo.visual_references_dropped(), 1u);
  a.step();
  EXPECT_LT(a.exo.walker().visual_weight(), shown) << "the clear, posted last, was lost";

  VisualReference at_hip = v;
  at_hip.ankle[7] = Vec2::Zero();
  EXPECT_THROW(a.exo.show_visual_reference(at_hip), std::invalid_argument);
  for (int i = 0; i < VisualMailbox::kCapacity; ++i) a.exo.clear_visual_reference();
  EXPECT_EQ(a.exo.visual_references_dropped(), 1u) << "the refused path was queued";
}

}  // namespace
}  // namespace exodyad::sim
