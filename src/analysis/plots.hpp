#pragma once
// The report's figures (PNG and SVG of each), laid out like the paper's:
//   trial_NN_angles       hip and knee angle over the normalized gait cycle, A and B, mean +/- SD
//   trial_NN_torque       desired vs measured interaction torque over the cycle, per user/joint
//   trial_NN_asymmetry    unidirectional trials: left vs right leg of each user
//   trial_NN_ankle_height task-space trials: both users' swing ankle height over time
//   mean_abs_diff         bars of the mean absolute angle difference: stiffness conditions
//                         (NC and zero-neutral couplings) left, neutral-angle conditions right
//   synchrony             bars of the heel-strike lag B - A per trial
//   loop_timing           histograms of the loop's tick start lateness (real time only) and
//                         tick time, log-spaced bins, the period marked
// Data files go to report/data/, gnuplot scripts to report/gnuplot/, gnuplot's output to
// report/gnuplot.log.
#include <filesystem>
#include <string>
#include <vector>

#include "analysis/metrics.hpp"
#include "log/loop_timing.hpp"

namespace exodyad::analysis {

struct PlotOutcome {
  std::vector<std::filesystem::path> files;  // every PNG and SVG written
  std::vector<std::string> errors;           // one per plot that failed
};

// `timing`: the session's loop timing record (nullptr: none recorded, no figure).
PlotOutcome write_plots(const std::filesystem::path& report_dir,
                        const std::vector<TrialMetrics>& trials, const log::LoopTiming* timing,
                        const std::string& gnuplot = "gnuplot");

}  // namespace exodyad::analysis
