#include "analysis/report.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>

#include "model/names.hpp"

namespace exodyad::analysis {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;
const char* const kUser[2] = {"A", "B"};
constexpr auto& kJoint = model::kJointKinds;
constexpr auto& kLeg = model::kLegTokens;

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (const char ch : s) {
    if (ch == '\n') continue;
    if (ch == '"') out += '"';
    out += ch;
  }
  return out + "\"";
}

std::string fmt(double v, int decimals) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string g(double v) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

class CsvOut {
 public:
  explicit CsvOut(std::ostringstream& out) : out_(out) {}
  void trial(const TrialMetrics& t) { t_ = &t; }
  // A number that cannot be computed has no line (metrics.txt says why).
  void row(const char* metric, const std::string& user, const std::string& joint,
           const std::string& leg, double mean, std::optional<double> sd, int n, const char* unit) {
    if (!std::isfinite(mean) || (sd && !std::isfinite(*sd))) return;
    out_ << t_->index << ',' << csv_field(t_->name) << ',' << csv_field(t_->condition) << ','
         << metric << ',' << user << ',' << joint << ',' << leg << ',' << g(mean) << ','
         << (sd ? g(*sd) : "") << ',' << n << ',' << unit << '\n';
  }
  void mean_sd(const char* metric, const std::string& user, const std::string& joint,
               const MeanSd& m, double scale, const char* unit) {
    if (m.n > 0) row(metric, user, joint, "both", m.mean * scale, m.sd * scale, m.n, unit);
  }

 private:
  std::ostringstream& out_;
  const TrialMetrics* t_ = nullptr;
};

void write_file(const std::filesystem::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary);
  out << text;
  out.flush();
  if (!out) throw SessionError(file.string() + ": cannot be written");
}

// What a number that cannot be computed prints instead, with why.
constexpr const char* kNonFinite = "n/a (the rows hold NaN, Inf or overflowing values)";

std::string quantity(double v, double scale, int decimals, const char* unit) {
  if (!std::isfinite(v * scale)) return kNonFinite;
  return fmt(v * scale, decimals) + " " + unit;
}

// Mean +/- SD; `none` says why there is no data point.
std::string pm(const MeanSd& m, double scale, int decimals, const char* unit, const char* none) {
  if (m.n == 0) return std::string("n/a (") + none + ")";
  if (!std::isfinite(m.mean * scale) || !std::isfinite(m.sd * scale)) return kNonFinite;
  return fmt(m.mean * scale, decimals) + " +/- " + fmt(m.sd * scale, decimals) + " " + unit +
         " (n=" + std::to_string(m.n) + ")";
}

}  // namespace

bool Report::complete() const {
  for (const TrialOutcome& t : trials)
    if (!t.metrics || t.row_count_mismatch) return false;
  return plots.errors.empty();
}

Report make_report(const std::filesystem::path& session_dir, const ReportOptions& options) {
  const Session session = load_session(session_dir);
  Report report;
  report.dir = session_dir / "report";
  report.warnings = session.warnings;
  std::error_code ec;
  std::filesystem::remove_all(report.dir, ec);
  std::filesystem::create_directories(report.dir, ec);
  if (ec) throw SessionError(report.dir.string() + ": cannot create: " + ec.message());

  std::vector<TrialMetrics> analysed;
  for (const log::TrialRecord& record : session.file.trials) {
    TrialOutcome out;
    out.record = record;
    TrialData data = load_trial(session, record);
    out.warnings = std::move(data.warnings);
    out.row_count_mismatch = data.row_count_mismatch;
    if (!data.error.empty()) {
      out.error = data.error;
    } else {
      out.metrics = analyse_trial(data, options.analysis);
      analysed.push_back(*out.metrics);
    }
    report.trials.push_back(std::move(out));
  }
  report.timing = session.file.loop_timing;  // before metrics.txt, which prints it first
  write_file(report.dir / "metrics.csv", metrics_csv(report));
  write_file(report.dir / "metrics.txt", metrics_text(report));
  if (options.plots)
    report.plots = write_plots(report.dir, analysed, report.timing ? &*report.timing : nullptr,
                               options.gnuplot);
  return report;
}

std::string metrics_csv(const Report& report) {
  std::ostringstream s;
  s << "trial,name,condition,metric,user,joint,leg,mean,sd,n,unit\n";
  CsvOut out(s);
  for (const TrialOutcome& o : report.trials) {
    if (!o.metrics) continue;
    const TrialMetrics& t = *o.metrics;
    out.trial(t);
    for (int u = 0; u < 2; ++u) {
      const UserMetrics& um = t.user[u];
      for (int l = 0; l < 2; ++l)
        out.row("gait_cycles", kUser[u], "", kLeg[l], um.cycles[l], std::nullopt, um.cycles[l],
                "1");
      out.mean_sd("stride_time", kUser[u], "", um.stride_time, 1, "s");
      for (int j = 0; j < 2; ++j) {
        for (int l = 0; l < 2; ++l)
          if (um.angle[j][l].cycles > 0)
            out.row("peak_flexion", kUser[u], kJoint[j], kLeg[l], um.peak_flexion[j][l] * kDeg,
                    std::nullopt, um.angle[j][l].cycles, "deg");
        if (um.angle[j][0].cycles > 0 && um.angle[j][1].cycles > 0)
          out.row("peak_flexion_asymmetry", kUser[u], kJoint[j], "L-R",
                  (um.peak_flexion[j][0] - um.peak_flexion[j][1]) * kDeg, std::nullopt,
                  um.angle[j][0].cycles + um.angle[j][1].cycles, "deg");
        for (int l = 0; l < 2; ++l)
          if (um.angle[j][l].cycles > 0)
            out.row("range_of_motion", kUser[u], kJoint[j], kLeg[l],
                    um.range_of_motion[j][l] * kDeg, std::nullopt, um.angle[j][l].cycles, "deg");
        if (um.angle[j][0].cycles > 0 && um.angle[j][1].cycles > 0)
          out.row("range_of_motion_asymmetry", kUser[u], kJoint[j], "L-R",
                  (um.range_of_motion[j][0] - um.range_of_motion[j][1]) * kDeg, std::nullopt,
                  um.angle[j][0].cycles + um.angle[j][1].cycles, "deg");
        if (um.has_tau_rms[j])
          out.row("tau_int_rms_error", kUser[u], kJoint[j], "both", um.tau_rms_error[j],
                  std::nullopt, um.angle[j][kBothLegs].cycles, "Nm");
      }
      if (t.kind == TrialKind::Task && um.has_swing)
        out.row("swing_ankle_height_peak", kUser[u], "", "", um.swing_height_peak, std::nullopt, 1,
                "m");
    }
    for (int j = 0; j < 2; ++j)
      out.mean_sd("mean_abs_angle_difference", "A-B", kJoint[j], t.mean_abs_diff[j], kDeg, "deg");
    out.mean_sd("heel_strike_lag", "B-A", "", t.sync_lag, 1, "s");
  }
  return s.str();
}

std::string metrics_text(const Report& report) {
  std::ostringstream s;
  for (const std::string& w : report.warnings) s << "warning: " << w << "\n";
  if (const auto& t = report.timing) {
    s << "\n" << log::timing_summary(*t) << "\n";
    if (!t->stepped) s << "  " << t->real_time << "\n";
  } else {
    s << "\nloop timing: not recorded (a session that did not close, or of an older version)\n";
  }
  for (const TrialOutcome& o : report.trials) {
    s << "\nTrial " << o.record.info.index << " '" << o.record.info.name << "' (" << o.record.file
      << ")\n";
    for (const std::string& w : o.warnings) s << "  warning: " << w << "\n";
    if (!o.metrics) {
      s << "  not analysed: " << o.error << "\n";
      continue;
    }
    const TrialMetrics& t = *o.metrics;
    s << "  condition              " << t.condition << " [" << to_string(t.kind) << "]\n"
      << "  normalized to          "
      << (t.normalized_to_a ? "user A's heel strikes" : "each user's own heel strikes") << "\n";
    s << "  gait cycles (L/R)      A " << t.user[0].cycles[0] << "/" << t.user[0].cycles[1]
      << "   B " << t.user[1].cycles[0] << "/" << t.user[1].cycles[1] << "\n";
    for (int u = 0; u < 2; ++u)
      s << "  stride time " << kUser[u] << "          "
        << pm(t.user[u].stride_time, 1, 3, "s", "no gait cycles") << "\n";
    for (int j = 0; j < 2; ++j)
      s << "  mean |A-B| " << kJoint[j] << (j == 0 ? " " : "") << "        "
        << pm(t.mean_abs_diff[j], kDeg, 2, "deg", "no gait cycles of both users") << "\n";
    s << "  heel-strike lag B-A    "
      << pm(t.sync_lag, 1, 3, "s", "no heel strikes of both users within half a stride") << "\n";
    for (int u = 0; u < 2; ++u) {
      const UserMetrics& um = t.user[u];
      if (!um.has_tau_rms[0] && !um.has_tau_rms[1]) continue;
      s << "  tau_int RMS error " << kUser[u] << "    hip "
        << quantity(um.tau_rms_error[0], 1, 2, "Nm") << ", knee "
        << quantity(um.tau_rms_error[1], 1, 2, "Nm") << "\n";
    }
    // Every walking trial, not only the unidirectional one: the uncoupled trial's left/right
    // difference is the users' own asymmetry, the baseline of what feedback or coupling adds.
    if (t.kind != TrialKind::Task)
      for (int u = 0; u < 2; ++u)
        for (int j = 0; j < 2; ++j) {
          const UserMetrics& um = t.user[u];
          if (um.angle[j][0].cycles == 0 || um.angle[j][1].cycles == 0) continue;
          s << "  peak flexion " << kUser[u] << " " << kJoint[j] << (j == 0 ? " " : "") << "     L "
            << quantity(um.peak_flexion[j][0], kDeg, 1, "deg") << ", R "
            << quantity(um.peak_flexion[j][1], kDeg, 1, "deg") << ", L-R "
            << quantity(um.peak_flexion[j][0] - um.peak_flexion[j][1], kDeg, 1, "deg") << "\n";
          s << "  range of motion " << kUser[u] << " " << kJoint[j] << (j == 0 ? " " : "") << "  L "
            << quantity(um.range_of_motion[j][0], kDeg, 1, "deg") << ", R "
            << quantity(um.range_of_motion[j][1], kDeg, 1, "deg") << ", L-R "
            << quantity(um.range_of_motion[j][0] - um.range_of_motion[j][1], kDeg, 1, "deg")
            << "\n";
        }
    if (t.kind == TrialKind::Task)
      for (int u = 0; u < 2; ++u)
        if (t.user[u].has_swing)
          s << "  swing ankle peak " << kUser[u] << "     "
            << quantity(t.user[u].swing_height_peak, 100, 1, "cm above the stance ankle") << "\n";
    for (const std::string& n : t.notes) s << "  note: " << n << "\n";
  }
  return s.str();
}

}  // namespace exodyad::analysis
