// The paper's metrics on synthetic sessions whose answers are known in closed form
// (paper_session.hpp derives each one).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>

#include "analysis/metrics.hpp"
#include "paper_session.hpp"

namespace exodyad::analysis {
namespace {

using testing::kPi;
using testing::rad;

constexpr double kDeg = 180.0 / kPi;

class PaperSession : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::filesystem::path(std::filesystem::path(::testing::TempDir()) /
                                     ("exodyad-metrics-" + std::to_string(::getpid())));
    std::filesystem::remove_all(*dir_);
    testing::write_session(*dir_, testing::paper_trials());
    session_ = new Session(load_session(*dir_));
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*dir_);
    delete session_;
    delete dir_;
  }
  static TrialMetrics trial(int index, int discard = 2) {
    const TrialData data = load_trial(*session_, session_->file.trials.at(index - 1));
    EXPECT_EQ(data.error, "");
    AnalysisOptions o;
    o.discard_cycles = discard;
    return analyse_trial(data, o);
  }
  static std::filesystem::path* dir_;
  static Session* session_;
};
std::filesystem::path* PaperSession::dir_ = nullptr;
Session* PaperSession::session_ = nullptr;

TEST_F(PaperSession, SessionReadsCleanly) {
  EXPECT_TRUE(session_->warnings.empty()) << session_->warnings.front();
  ASSERT_EQ(session_->file.trials.size(), 5u);
}

TEST_F(PaperSession, UncoupledTrialUsesOwnHeelStrikes) {
  const TrialMetrics m = trial(1);
  EXPECT_EQ(m.kind, TrialKind::Uncoupled);
  EXPECT_EQ(m.condition, "NC");
  EXPECT_FALSE(m.normalized_to_a);
  // Strikes: A left at 33 + 200k (k = 0..12), right 133 + 200k (k = 0..11); B 25 ticks later
  // (left k = 0..11). Cycles = strikes - 1, minus the 2 discarded.
  EXPECT_EQ(m.user[0].cycles, (std::array<int, 2>{10, 9}));
  EXPECT_EQ(m.user[1].cycles, (std::array<int, 2>{9, 9}));
  EXPECT_NEAR(m.user[0].stride_time.mean, 0.6, 1e-9);
  EXPECT_NEAR(m.user[0].stride_time.sd, 0, 1e-9);
  // A's i-th cycle paired with B's i-th, per leg: min(10, 9) + min(9, 9) data points.
  EXPECT_EQ(m.mean_abs_diff[kHip].n, 18);
  EXPECT_NEAR(m.mean_abs_diff[kHip].mean * kDeg, 10.0, 1e-6);
  EXPECT_NEAR(m.mean_abs_diff[kHip].sd * kDeg, 0.0, 1e-6);
  EXPECT_NEAR(m.mean_abs_diff[kKnee].mean * kDeg, 0.0, 1e-6);
  // A's left hip at 25 %: 10 + 20 +- 2 deg over 10 cycles (5 each): mean 30, sample SD
  // 2 sqrt(10/9).
  const Profile& hip_l = m.user[0].angle[kHip][kLeft];
  ASSERT_EQ(hip_l.mean.size(), 101u);
  EXPECT_NEAR(hip_l.mean[25] * kDeg, 30.0, 1e-6);
  EXPECT_NEAR(hip_l.sd[25] * kDeg, 2 * std::sqrt(10.0 / 9.0), 1e-6);
  // Knee peak (knee_amp) at 50 %.
  EXPECT_NEAR(m.user[1].angle[kKnee][kBothLegs].mean[50] * kDeg, 30.0, 1e-6);
  // B strikes 0.075 s after A (A's strikes from the third on, both legs: 10 + 10 pairs; A's last
  // left strike has no partner within half a stride).
  EXPECT_EQ(m.sync_lag.n, 20);
  EXPECT_NEAR(m.sync_lag.mean, 0.075, 1e-9);
  EXPECT_NEAR(m.sync_lag.sd, 0.0, 1e-9);
  // Measured = desired + 1 Nm everywhere.
  EXPECT_NEAR(m.user[0].tau_rms_error[kHip], 1.0, 1e-9);
  EXPECT_NEAR(m.user[1].tau_rms_error[kKnee], 1.0, 1e-9);
}

TEST_F(PaperSession, CoupledTrialIsNormalizedToUserA) {
  const TrialMetrics m = trial(2);
  EXPECT_EQ(m.kind, TrialKind::JointBidirectional);
  EXPECT_TRUE(m.normalized_to_a);
  EXPECT_FALSE(m.neutral_offset);
  EXPECT_EQ(m.condition, "K=30 Nm/rad C=4 Nm s/rad");
  EXPECT_EQ(m.user[1].cycles, m.user[0].cycles) << "B is cut at A's heel strikes";
  // B's hip on A's cycle at 25 %: 20 sin(2 pi (1/4 - 1/8)) deg.
  EXPECT_NEAR(m.user[1].angle[kHip][kBothLegs].mean[25] * kDeg, 20 * std::sin(kPi / 4), 1e-6);
  EXPECT_NEAR(m.user[0].angle[kHip][kBothLegs].mean[25] * kDeg, 20.0, 1e-6);
  // |f(p) - f(p - d)| for f = a sin(2 pi p): 2a sin(pi d) |cos(...)|, mean 4a sin(pi d) / pi.
  // The trapezoidal mean over 100 intervals differs from the integral only near the two kinks
  // of |cos| (at most slope * h^2 / 4 each = 96 * 1e-4 / 4 deg): tolerance 0.01 deg.
  EXPECT_EQ(m.mean_abs_diff[kHip].n, 19);
  EXPECT_NEAR(m.mean_abs_diff[kHip].mean * kDeg, 80 * std::sin(kPi / 8) / kPi, 0.01);
  EXPECT_NEAR(m.mean_abs_diff[kKnee].mean * kDeg, 60 * std::sin(kPi / 8) / kPi, 0.01);
  EXPECT_NEAR(m.sync_lag.mean, 0.075, 1e-9);
}

TEST_F(PaperSession, NeutralAngleTrial) {
  const TrialMetrics m = trial(3);
  EXPECT_TRUE(m.neutral_offset);
  EXPECT_EQ(m.condition, "K=70 Nm/rad C=10 Nm s/rad q0 hip=30 deg");
  EXPECT_NEAR(m.mean_abs_diff[kHip].mean * kDeg, 10.0, 1e-6);
  EXPECT_NEAR(m.mean_abs_diff[kKnee].mean * kDeg, 0.0, 1e-6);
  EXPECT_NEAR(m.sync_lag.mean, 0.0, 1e-9);
  EXPECT_NEAR(m.sync_lag.sd, 0.0, 1e-9);
}

TEST_F(PaperSession, UnidirectionalAsymmetryAtPeakFlexion) {
  const TrialMetrics m = trial(4);
  EXPECT_EQ(m.kind, TrialKind::JointUnidirectional);
  EXPECT_EQ(m.condition, "B follows A, K=100 Nm/rad C=10 Nm s/rad");
  const auto asym = [&](int u, int j) {
    return (m.user[u].peak_flexion[j][kLeft] - m.user[u].peak_flexion[j][kRight]) * kDeg;
  };
  EXPECT_NEAR(asym(0, kHip), 15.0, 1e-6);
  EXPECT_NEAR(asym(0, kKnee), 36.0, 1e-6);
  EXPECT_NEAR(asym(1, kHip), 15.0, 1e-6);
  EXPECT_NEAR(asym(1, kKnee), 30.0, 1e-6);
  EXPECT_NEAR(m.user[0].peak_flexion[kKnee][kLeft] * kDeg, 60.0, 1e-6);
  // Range of motion: hip = offset + amp sin (2 amp, both extremes on the 1 % grid at 25 and
  // 75 %), knee = amp (1 - cos) / 2 (amp, from 0 % to 50 %).
  const auto rom = [&](int u, int j, int l) { return m.user[u].range_of_motion[j][l] * kDeg; };
  EXPECT_NEAR(rom(0, kHip, kLeft), 60.0, 1e-6);
  EXPECT_NEAR(rom(0, kHip, kRight), 30.0, 1e-6);
  EXPECT_NEAR(rom(0, kKnee, kLeft) - rom(0, kKnee, kRight), 36.0, 1e-6);
  EXPECT_NEAR(rom(1, kHip, kLeft) - rom(1, kHip, kRight), 30.0, 1e-6);
  EXPECT_NEAR(rom(1, kKnee, kRight), 20.0, 1e-6);
}

TEST_F(PaperSession, TaskSpaceAnkleHeights) {
  const TrialMetrics m = trial(5);
  EXPECT_EQ(m.kind, TrialKind::Task);
  EXPECT_EQ(m.condition, "B follows A, task Ky=250 N/m Cy=50 N s/m");
  ASSERT_TRUE(m.user[0].has_swing && m.user[1].has_swing);
  EXPECT_NEAR(m.user[0].swing_height_peak, 0.4, 1e-9);
  EXPECT_NEAR(m.user[1].swing_height_peak, 0.3, 1e-9);
  EXPECT_EQ(m.swing_time[0].size(), 1000u);
  EXPECT_EQ(m.user[0].cycles, (std::array<int, 2>{0, 0}));
  ASSERT_FALSE(m.notes.empty());
  EXPECT_NE(m.notes[0].find("no gait cycle"), std::string::npos) << m.notes[0];
}

TEST_F(PaperSession, DiscardedCyclesAreConfigurable) {
  EXPECT_EQ(trial(1, 0).user[0].cycles, (std::array<int, 2>{12, 11}));
  EXPECT_EQ(trial(1, 5).user[0].cycles, (std::array<int, 2>{7, 6}));
}

TEST(Gait, CyclesResampleAndMeans) {
  const std::vector<double> strikes{1, 2, 3.5, 4};
  const auto cycles = gait_cycles(strikes, 1);
  ASSERT_EQ(cycles.size(), 2u);
  EXPECT_EQ(cycles[0].start, 2);
  EXPECT_EQ(cycles[1].end, 4);
  // A ramp q = 2 t sampled every 0.3 s, resampled on [0.5, 2.5] at 5 points: exact for a line.
  std::vector<log::TickRow> rows(10);
  for (int i = 0; i < 10; ++i) {
    rows[i].time = 0.3 * i;
    rows[i].q[1] = 2 * rows[i].time;
  }
  std::vector<double> out(5);
  ASSERT_TRUE(resample(rows, {Signal::Angle, 1}, {0.5, 2.5}, out));
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(out[i], 2 * (0.5 + 0.5 * i), 1e-12);
  EXPECT_FALSE(resample(rows, {Signal::Angle, 1}, {0.5, 3.0}, out)) << "beyond the last row";
  // Trapezoid of 0,1,2,3,4 over 4 intervals: (0/2 + 1 + 2 + 3 + 4/2) / 4 = 2.
  const std::vector<double> line{0, 1, 2, 3, 4};
  EXPECT_DOUBLE_EQ(cycle_mean(line), 2.0);
  const std::vector<double> v{2, 4, 4, 4, 5, 5, 7, 9};
  const MeanSd m = mean_sd(v);
  EXPECT_DOUBLE_EQ(m.mean, 5.0);
  EXPECT_NEAR(m.sd, std::sqrt(32.0 / 7.0), 1e-12);  // sum of squares 32, n - 1 = 7
}

}  // namespace
}  // namespace exodyad::analysis

namespace exodyad::analysis {
namespace {

TEST(Metrics, TrialWithoutRowsGivesNotesNotNumbers) {
  TrialData empty;
  empty.record.info = testing::joint_trial(7, "empty", 30, 4);
  const TrialMetrics m = analyse_trial(empty, {});
  EXPECT_EQ(m.mean_abs_diff[kHip].n, 0);
  EXPECT_EQ(m.sync_lag.n, 0);
  EXPECT_EQ(m.user[0].cycles, (std::array<int, 2>{0, 0}));
  EXPECT_FALSE(m.user[0].has_tau_rms[kHip]);
  EXPECT_EQ(m.notes.size(), 3u);  // A, B, synchrony
}

}  // namespace
}  // namespace exodyad::analysis
