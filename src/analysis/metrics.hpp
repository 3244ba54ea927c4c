#pragma once
// The paper's metrics for one trial (Section IV of the ICORR 2023 paper), from its rows alone:
// - joint angles over the normalized gait cycle, mean +/- SD, per user, joint and leg (and both
//   legs pooled, as the paper's figures: "all steps of both legs");
// - normalization: to each user's own heel strikes in trials without coupling, to user A's
//   heel strikes (of the same leg) in coupled trials, so that a coupled pair's timing shows;
// - mean absolute hip/knee angle difference between the users: one data point per leg and gait
//   cycle (the trapezoidal mean of |q_A - q_B| over the normalized cycle); in uncoupled trials
//   the i-th analysed cycle of A is paired with the i-th of B (both on their own heel strikes);
// - desired vs measured interaction torque over the cycle, and its RMS error over the analysed
//   span (from the first analysed heel strike to the last);
// - each user's left minus right peak flexion (max of the mean curve) and range of motion (max
//   minus min), in every walking trial: the uncoupled one is the users' own asymmetry, the
//   baseline of what a unidirectional trial's feedback and coupling add;
// - task-space trials: the swing ankle's height over time (relative to the stance ankle);
// - synchrony: lag of each of B's heel strikes after A's nearest one of the same leg (within
//   half of A's stride), mean and SD.
// The first discard_cycles gait cycles of each leg are dropped (the paper: two).
#include <array>
#include <string>
#include <vector>

#include "analysis/gait.hpp"
#include "analysis/session_reader.hpp"

namespace exodyad::analysis {

struct AnalysisOptions {
  int discard_cycles = 2;
  int points = 101;  // samples of a normalized cycle, 0..100 %
};

enum JointIndex { kHip = 0, kKnee = 1 };
enum LegIndex { kLeft = 0, kRight = 1, kBothLegs = 2 };

enum class TrialKind {
  Uncoupled,            // no coupling (the paper's NC)
  JointBidirectional,   // eq. 1, both users (soft, hard, non-zero neutral angles)
  JointUnidirectional,  // eq. 1 acting on one user only (B follows A, or A follows B)
  JointAsymmetric,      // both channels with their own gains
  Task,                 // eq. 2, between the swing ankles
};
const char* to_string(TrialKind kind);

struct UserMetrics {
  std::array<int, 2> cycles{};  // analysed cycles per leg (on this user's normalization basis)
  Profile angle[2][3];          // [joint][leg] rad
  Profile tau_int[2][3];        // Nm, measured
  Profile tau_des[2][3];        // Nm, desired
  std::array<double, 2> tau_rms_error{};  // Nm [hip, knee], both legs pooled
  std::array<bool, 2> has_tau_rms{};
  MeanSd stride_time;                                   // s, from this user's own heel strikes
  std::array<std::array<double, 2>, 2> peak_flexion{};  // [joint][leg] rad
  // Max minus min of the mean curve, [joint][leg] rad: where a change shows in extension (the
  // scaled path of the visual feedback lengthens the stride backward as much as forward).
  std::array<std::array<double, 2>, 2> range_of_motion{};
  bool has_swing = false;
  double swing_height_peak = 0;  // m, highest swing ankle above the stance ankle
};

struct TrialMetrics {
  int index = 0;
  std::string name;
  std::string file;
  TrialKind kind = TrialKind::Uncoupled;
  std::string condition;  // "NC", "K=30 Nm/rad C=4 Nm s/rad", ...
  bool normalized_to_a = false;
  bool neutral_offset = false;  // joint coupling with a non-zero q0 (the paper's right bar panel)
  std::array<UserMetrics, 2> user;
  std::array<MeanSd, 2> mean_abs_diff;  // rad [hip, knee]
  MeanSd sync_lag;                      // s
  std::vector<std::string> notes;       // why something could not be computed
  // Task-space plot, per user: time (s) and swing ankle height above the stance ankle (m, NaN
  // outside single stance), decimated to at most a few thousand points.
  std::array<std::vector<double>, 2> swing_time, swing_height;
};

TrialKind trial_kind(const log::CouplingDescription& coupling);
std::string condition_label(const log::TrialInfo& info);

// `data` must have no error. Never throws for missing gait cycles (notes say why).
TrialMetrics analyse_trial(const TrialData& data, const AnalysisOptions& options);

}  // namespace exodyad::analysis
