#pragma once
// `exodyad report SESSION_DIR`: reads the session folder, analyses every trial and writes
// SESSION_DIR/report/ (replaced if it exists):
//   metrics.csv   one line per number: trial,name,condition,metric,user,joint,leg,mean,sd,n,unit
//   metrics.txt   the loop's timing, then the metrics as a readable table (what the command
//                 prints)
//   *.png, *.svg  the figures (analysis/plots.hpp), unless plots are off
// A damaged trial CSV is reported with its file and line and the other trials still report.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "analysis/metrics.hpp"
#include "analysis/plots.hpp"
#include "analysis/session_reader.hpp"

namespace exodyad::analysis {

struct ReportOptions {
  AnalysisOptions analysis;
  bool plots = true;
  std::string gnuplot = "gnuplot";  // program name or path
};

struct TrialOutcome {
  log::TrialRecord record;
  std::optional<TrialMetrics> metrics;  // nullopt: see error
  std::string error;
  std::vector<std::string> warnings;
  bool row_count_mismatch = false;  // TrialData::row_count_mismatch
};

struct Report {
  std::filesystem::path dir;          // SESSION_DIR/report
  std::vector<std::string> warnings;  // about the session as a whole
  std::vector<TrialOutcome> trials;
  PlotOutcome plots;
  std::optional<log::LoopTiming> timing;  // session.json's loop_timing, if recorded
  // Every trial analysed from all its rows, and every plot made.
  bool complete() const;
};

// Throws SessionError if session_dir is not a readable session or report/ cannot be written.
Report make_report(const std::filesystem::path& session_dir, const ReportOptions& options);

std::string metrics_csv(const Report& report);
std::string metrics_text(const Report& report);

}  // namespace exodyad::analysis
