// exodyad report end to end: files written, gnuplot really run (PNG and SVG checked), damaged
// trial CSVs named by file and line while the other trials still report, and the CLI.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <fstream>
#include <limits>
#include <sstream>

#include "analysis/gnuplot.hpp"
#include "analysis/report.hpp"
#include "paper_session.hpp"

namespace exodyad::analysis {
namespace {

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void spit(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

std::uint32_t be32(const std::string& s, std::size_t at) {
  return (std::uint32_t(std::uint8_t(s[at])) << 24) |
         (std::uint32_t(std::uint8_t(s[at + 1])) << 16) |
         (std::uint32_t(std::uint8_t(s[at + 2])) << 8) | std::uint32_t(std::uint8_t(s[at + 3]));
}

struct PngInfo {
  bool valid = false;
  std::uint32_t width = 0, height = 0;
  std::size_t idat_bytes = 0;
};

// Walks the chunks of a PNG (signature, IHDR, IDAT..., IEND; ISO/IEC 15948).
PngInfo png_info(const std::string& s) {
  PngInfo info;
  if (s.size() < 33 || s.compare(0, 8, "\x89PNG\r\n\x1a\n") != 0) return info;
  std::size_t at = 8;
  bool end = false;
  while (at + 12 <= s.size() && !end) {
    const std::uint32_t len = be32(s, at);
    const std::string type = s.substr(at + 4, 4);
    if (type == "IHDR") {
      info.width = be32(s, at + 8);
      info.height = be32(s, at + 12);
    }
    if (type == "IDAT") info.idat_bytes += len;
    end = type == "IEND";
    at += 12 + len;
  }
  info.valid = end && info.width > 0;
  return info;
}

struct CliRun {
  int status = -1;
  std::string out, err;
};
CliRun exodyad(const std::vector<std::string>& args);

class ReportTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new std::filesystem::path(std::filesystem::path(::testing::TempDir()) /
                                      ("exodyad-report-" + std::to_string(::getpid())));
    std::filesystem::remove_all(*root_);
    testing::write_session(*root_ / "session", testing::paper_trials());
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*root_);
    delete root_;
  }
  // A fresh copy of the session to damage.
  static std::filesystem::path copy(const std::string& name) {
    const auto dir = *root_ / name;
    std::filesystem::remove_all(dir);
    std::filesystem::copy(*root_ / "session", dir, std::filesystem::copy_options::recursive);
    return dir;
  }
  static std::filesystem::path* root_;
};
std::filesystem::path* ReportTest::root_ = nullptr;

TEST_F(ReportTest, WritesMetricsAndRealPlots) {
  const auto dir = copy("plots");
  const Report r = make_report(dir, {});
  for (const std::string& e : r.plots.errors) ADD_FAILURE() << e;
  EXPECT_TRUE(r.complete());
  ASSERT_EQ(r.trials.size(), 5u);

  // Trials 1-4 walk: angles and torque; trial 4 asymmetry; trial 5 ankle height; two bar plots.
  const std::vector<std::string> expected{
      "trial_01_angles",    "trial_01_torque",       "trial_02_angles", "trial_02_torque",
      "trial_03_angles",    "trial_03_torque",       "trial_04_angles", "trial_04_torque",
      "trial_04_asymmetry", "trial_05_ankle_height", "mean_abs_diff",   "synchrony"};
  EXPECT_EQ(r.plots.files.size(), 2 * expected.size());
  for (const std::string& name : expected) {
    const PngInfo png = png_info(slurp(r.dir / (name + ".png")));
    EXPECT_TRUE(png.valid) << name << ".png is not a complete PNG";
    EXPECT_GE(png.width, 900u) << name;
    // A blank 900x500 canvas deflates to a few hundred bytes; curves, text and fills do not.
    EXPECT_GT(png.idat_bytes, 8000u) << name << ".png looks empty";
    const std::string svg = slurp(r.dir / (name + ".svg"));
    EXPECT_NE(svg.find("<svg"), std::string::npos) << name;
    std::size_t paths = 0;
    for (std::size_t at = svg.find("<path"); at != std::string::npos;
         at = svg.find("<path", at + 1))
      ++paths;
    EXPECT_GT(paths, 10u) << name << ".svg has no plot paths";
  }
  // The trial name with quotes reached the title safely.
  EXPECT_NE(slurp(r.dir / "trial_04_asymmetry.svg").find("uni 'B follows A'"), std::string::npos);

  const std::string csv = slurp(r.dir / "metrics.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "trial,name,condition,metric,user,joint,leg,mean,sd,n,unit");
  EXPECT_NE(csv.find("\n1,nc,NC,mean_abs_angle_difference,A-B,hip,both,10,"), std::string::npos)
      << csv.substr(0, 2000);
  EXPECT_NE(csv.find("\n1,nc,NC,heel_strike_lag,B-A,,both,0.075,"), std::string::npos);
  EXPECT_NE(csv.find("peak_flexion_asymmetry,A,knee,L-R,36,"), std::string::npos);
  EXPECT_NE(csv.find("swing_ankle_height_peak,A,,,0.4,"), std::string::npos);
  const std::string txt = slurp(r.dir / "metrics.txt");
  EXPECT_EQ(txt, metrics_text(r));
  EXPECT_NE(txt.find("mean |A-B| hip         10.00 +/- 0.00 deg (n=18)"), std::string::npos) << txt;
}

TEST_F(ReportTest, DamagedTrialIsNamedByFileAndLineAndOthersStillReport) {
  const auto dir = copy("damaged");
  // Trial 2: line 51 (the 50th row) gets a non-number in q_hip_l.
  {
    const auto file = dir / "trial_02_soft.csv";
    std::string text = slurp(file);
    std::size_t at = 0;
    for (int line = 1; line < 51; ++line) at = text.find('\n', at) + 1;
    const std::string header = text.substr(0, text.find('\n'));
    int column = 0;
    for (std::size_t c = 0; c < header.find("q_hip_l"); ++c) column += header[c] == ',';
    std::size_t field = at;
    for (int c = 0; c < column; ++c) field = text.find(',', field) + 1;
    text.replace(field, text.find(',', field) - field, "abc");
    spit(file, text);
  }
  // Trial 3: cut in the middle of its last row, as a crash during a write would.
  const auto trial3 = dir / "trial_03_hard_q0_hip.csv";
  std::string text3 = slurp(trial3);
  const auto lines3 = std::count(text3.begin(), text3.end(), '\n');
  spit(trial3, text3.substr(0, text3.size() - 25));

  ReportOptions o;
  o.plots = false;
  const Report r = make_report(dir, o);
  ASSERT_EQ(r.trials.size(), 5u);
  EXPECT_FALSE(r.complete());
  EXPECT_FALSE(r.trials[1].metrics);
  EXPECT_EQ(r.trials[1].error,
            (dir / "trial_02_soft.csv").string() + ":51: column q_hip_l: 'abc' is not a number");
  ASSERT_TRUE(r.trials[2].metrics) << r.trials[2].error;
  ASSERT_EQ(r.trials[2].warnings.size(), 2u);
  EXPECT_NE(r.trials[2].warnings[0].find(trial3.string() + ":" + std::to_string(lines3) +
                                         ": truncated last line"),
            std::string::npos)
      << r.trials[2].warnings[0];
  // The row it lost is one fewer than session.json recorded.
  const std::uint64_t rows3 = r.trials[2].record.rows;
  EXPECT_EQ(r.trials[2].warnings[1], trial3.string() + ": holds " + std::to_string(rows3 - 1) +
                                         " rows, but session.json records " +
                                         std::to_string(rows3) + " for trial 3 (rows are missing)");
  for (int i : {0, 3, 4}) EXPECT_TRUE(r.trials[i].metrics) << i;
  const std::string csv = slurp(r.dir / "metrics.csv");
  EXPECT_EQ(csv.find("\n2,soft,"), std::string::npos);
  EXPECT_NE(csv.find("\n3,hard q0 hip,"), std::string::npos);
  EXPECT_NE(slurp(r.dir / "metrics.txt").find("not analysed: " + r.trials[1].error),
            std::string::npos);
}

TEST_F(ReportTest, MissingOrBrokenSessionFoldersAreSessionErrors) {
  EXPECT_THROW(make_report(*root_ / "nope", {}), SessionError);
  const auto dir = copy("broken");
  std::string json = slurp(dir / "session.json");
  spit(dir / "session.json", json.substr(0, json.size() / 2));
  try {
    make_report(dir, {});
    ADD_FAILURE();
  } catch (const SessionError& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "session.json").string() + ": at line"),
              std::string::npos)
        << e.what();
  }
  // A trial whose file is missing: an error if session.json says it had rows.
  std::filesystem::remove(dir / "trial_05_task.csv");
  // A session that never closed (crash): reported, with its trials.
  const std::string closed = "\"closed\": true";
  json.replace(json.find(closed), closed.size(), "\"closed\": false");
  spit(dir / "session.json", json);
  ReportOptions o;
  o.plots = false;
  const Report r = make_report(dir, o);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings[0].find("did not close cleanly"), std::string::npos);
  EXPECT_EQ(r.trials[4].error,
            (dir / "trial_05_task.csv").string() + ": cannot be read (missing?)");
  EXPECT_TRUE(r.trials[3].metrics);
  EXPECT_FALSE(r.complete());
}

// A trial CSV cut down to its header while session.json records its rows: the report warns
// with the file and both counts, and is not complete (exit status 1).
TEST_F(ReportTest, ATrialCsvWithFewerRowsThanTheSessionRecordsIsWarnedAbout) {
  const auto dir = copy("header_only");
  const auto file = dir / "trial_01_nc.csv";
  const std::string text = slurp(file);
  spit(file, text.substr(0, text.find('\n') + 1));
  ReportOptions o;
  o.plots = false;
  const Report r = make_report(dir, o);
  ASSERT_EQ(r.trials.size(), 5u);
  const std::uint64_t rows = r.trials[0].record.rows;
  ASSERT_GT(rows, 0u);
  ASSERT_EQ(r.trials[0].warnings.size(), 1u);
  EXPECT_EQ(r.trials[0].warnings[0], file.string() + ": holds 0 rows, but session.json records " +
                                         std::to_string(rows) + " for trial 1 (rows are missing)");
  EXPECT_TRUE(r.trials[0].row_count_mismatch);
  EXPECT_FALSE(r.complete());
  for (int i = 1; i < 5; ++i) EXPECT_TRUE(r.trials[i].warnings.empty()) << i;
  // What it holds is still analysed: nothing, and the table says why.
  const std::string txt = slurp(r.dir / "metrics.txt");
  EXPECT_NE(txt.find("  warning: " + r.trials[0].warnings[0]), std::string::npos) << txt;
  EXPECT_NE(txt.find("stride time A          n/a (no gait cycles)"), std::string::npos) << txt;

  const CliRun cli = exodyad({"report", "--no-plots", dir.string()});
  EXPECT_EQ(cli.status, 1);
  EXPECT_NE(cli.err.find("exodyad report: warning: " + r.trials[0].warnings[0]), std::string::npos)
      << cli.err;
}

// Rows with NaN angles and an overflowing torque (a faulted exo logs non-finite values): every
// number that cannot be computed reads "n/a" with why, never nan or inf, in both files.
TEST_F(ReportTest, NumbersThatCannotBeComputedAreNotAvailableWithTheReason) {
  std::vector<testing::SyntheticTrial> trials = testing::paper_trials();
  trials.resize(1);
  trials[0].extra = [](int exo, std::int64_t tick, log::TickRow& r) {
    if (exo == 0 && tick >= 700 && tick < 710) r.q[1] = std::numeric_limits<double>::quiet_NaN();
    if (exo == 1 && tick == 900) r.tau_int[2] = 1e300;
  };
  const auto dir = *root_ / "non_finite";
  std::filesystem::remove_all(dir);
  testing::write_session(dir, trials);
  ReportOptions o;
  o.plots = false;
  const Report r = make_report(dir, o);
  ASSERT_TRUE(r.trials.at(0).metrics) << r.trials[0].error;
  const std::string txt = slurp(r.dir / "metrics.txt");
  const std::string csv = slurp(r.dir / "metrics.csv");
  for (const std::string& text : {txt, csv})
    for (const char* bad : {"nan", "inf"})  // as printf writes them
      EXPECT_EQ(text.find(bad), std::string::npos) << bad << " in\n" << text;
  EXPECT_NE(txt.find("mean |A-B| hip         n/a (the rows hold NaN, Inf or overflowing values)"),
            std::string::npos)
      << txt;
  EXPECT_NE(txt.find("tau_int RMS error B    hip 1.00 Nm, knee n/a (the rows hold NaN, Inf or "
                     "overflowing values)"),
            std::string::npos)
      << txt;
  EXPECT_NE(txt.find("peak flexion A hip      L n/a (the rows hold NaN, Inf or overflowing "
                     "values), R 30.0 deg"),
            std::string::npos)
      << txt;
  // The knee, untouched, is still computed.
  EXPECT_NE(txt.find("mean |A-B| knee        0.00 +/- 0.00 deg"), std::string::npos) << txt;
  EXPECT_EQ(csv.find("mean_abs_angle_difference,A-B,hip"), std::string::npos) << csv;
  EXPECT_NE(csv.find("mean_abs_angle_difference,A-B,knee"), std::string::npos) << csv;
}

// A session folder named relative to the working directory (as the README's `exodyad report
// sessions/...` does): gnuplot runs in the report folder, and its log must still be found.
TEST_F(ReportTest, ARelativeSessionFolderGetsItsFigures) {
  copy("relative");
  const std::filesystem::path cwd = std::filesystem::current_path();
  std::filesystem::current_path(*root_);
  const Report r = make_report("relative", {});
  std::filesystem::current_path(cwd);
  for (const std::string& e : r.plots.errors) ADD_FAILURE() << e;
  EXPECT_EQ(r.plots.files.size(), 24u);
  EXPECT_TRUE(r.complete());
  EXPECT_TRUE(std::filesystem::exists(*root_ / "relative/report/gnuplot.log"));
}

TEST_F(ReportTest, MissingGnuplotIsAPlotErrorNotACrash) {
  ReportOptions o;
  o.gnuplot = "exodyad-no-such-gnuplot";
  const Report r = make_report(copy("nognuplot"), o);
  ASSERT_FALSE(r.plots.errors.empty());
  EXPECT_NE(r.plots.errors[0].find("'exodyad-no-such-gnuplot' not found"), std::string::npos)
      << r.plots.errors[0];
  EXPECT_FALSE(r.complete());
}

// A session.json with the loop's timing (as `exodyad run` leaves it): the report prints its line
// and gnuplot draws its histograms; a stepped clock's record has the tick time panel only; a
// folder without the record says so.
log::LoopTiming timing_record(bool stepped) {
  log::TimingHistogram late, tick;
  for (int k = 0; k < 2000; ++k) {
    late.add(20 + (k % 97) * (k % 7 == 0 ? 30 : 1));
    tick.add(60 + (k % 53));
  }
  log::LoopTiming t;
  t.stepped = stepped;
  t.period_us = 3003.003;
  t.ticks = 2000;
  t.overruns = 1;
  t.skipped_periods = 3;
  t.sched_fifo = !stepped;
  t.sched_priority = stepped ? 0 : 80;
  t.memory_locked = !stepped;
  t.real_time = stepped ? "real-time: not asked (stepped clock)"
                        : "real-time: SCHED_FIFO 80 granted, memory locked";
  if (!stepped) t.lateness = log::TimingDistribution::of(late);
  t.compute = log::TimingDistribution::of(tick);
  return t;
}

// `trials`: false keeps only the timing figure to draw.
std::filesystem::path with_timing(const std::filesystem::path& dir, bool stepped,
                                  bool trials = true) {
  log::SessionFile s = log::read_session_json(dir / "session.json");
  s.loop_timing = timing_record(stepped);
  if (!trials) s.trials.clear();
  spit(dir / "session.json", log::to_json(s));
  return dir;
}

TEST_F(ReportTest, TheLoopTimingIsPrintedAndDrawnByGnuplot) {
  ReportOptions o;
  const Report r = make_report(with_timing(copy("timing"), false), o);
  for (const std::string& e : r.plots.errors) ADD_FAILURE() << e;
  EXPECT_TRUE(r.complete());
  ASSERT_TRUE(r.timing);
  // What `exodyad report` prints and the metrics.txt it writes, which a user opens later.
  EXPECT_EQ(slurp(r.dir / "metrics.txt"), metrics_text(r));
  const std::string txt = metrics_text(r);
  EXPECT_NE(txt.find("\n" + log::timing_summary(*r.timing) + "\n"), std::string::npos) << txt;
  EXPECT_NE(txt.find("real-time: SCHED_FIFO 80 granted, memory locked"), std::string::npos);
  const PngInfo png = png_info(slurp(r.dir / "loop_timing.png"));
  EXPECT_TRUE(png.valid) << "loop_timing.png is not a complete PNG";
  EXPECT_GT(png.idat_bytes, 8000u) << "loop_timing.png looks empty";
  const std::string svg = slurp(r.dir / "loop_timing.svg");
  EXPECT_NE(svg.find("tick start lateness: p50 "), std::string::npos);
  EXPECT_NE(svg.find("tick time (start to snapshot): p50 "), std::string::npos);
  EXPECT_NE(svg.find("1 overruns, 3 skipped periods"), std::string::npos);
  EXPECT_EQ(r.plots.files.size(), 26u) << "the trials' 24 files and the timing's 2";

  const Report stepped = make_report(with_timing(copy("timing_stepped"), true, false), o);
  for (const std::string& e : stepped.plots.errors) ADD_FAILURE() << e;
  const std::string stepped_svg = slurp(stepped.dir / "loop_timing.svg");
  EXPECT_EQ(stepped_svg.find("lateness:"), std::string::npos) << "no lateness panel";
  EXPECT_NE(stepped_svg.find("tick time (start to snapshot)"), std::string::npos);
  EXPECT_NE(metrics_text(stepped).find("no start lateness (simulated time)"), std::string::npos);

  o.plots = false;
  const Report none = make_report(copy("timing_none"), o);
  EXPECT_FALSE(none.timing);
  EXPECT_NE(metrics_text(none).find("loop timing: not recorded"), std::string::npos);
}

TEST(Gnuplot, QuoteEscapesQuotesAndBackslashesAndDropsControls) {
  EXPECT_EQ(gnuplot_quote("it's"), "\"it's\"");
  EXPECT_EQ(gnuplot_quote("a\nb\"c\\"), "\"ab\\\"c\\\\\"");
}

// The CLI: run the built binary.
CliRun exodyad(const std::vector<std::string>& args) {
  const std::string base =
      ::testing::TempDir() + "/exodyad-report-cli-" + std::to_string(::getpid());
  std::vector<std::string> argv_s{EXODYAD_BINARY_DIR "/src/cli/exodyad"};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (!std::freopen((base + ".out").c_str(), "w", stdout) ||
        !std::freopen((base + ".err").c_str(), "w", stderr))
      ::_exit(99);
    ::execv(argv[0], argv.data());
    ::_exit(98);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  CliRun r;
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(base + ".out");
  r.err = slurp(base + ".err");
  std::filesystem::remove(base + ".out");
  std::filesystem::remove(base + ".err");
  return r;
}

TEST_F(ReportTest, CommandLine) {
  ASSERT_EQ(::access(EXODYAD_BINARY_DIR "/src/cli/exodyad", X_OK), 0) << "build exodyad first";
  CliRun r = exodyad({"report", "--help"});
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("usage: exodyad report SESSION_DIR"), std::string::npos);
  EXPECT_NE(r.out.find("--discard-cycles"), std::string::npos);

  for (const std::vector<std::string>& bad : {std::vector<std::string>{"report"},
                                              {"report", "a", "b"},
                                              {"report", "--bogus", "a"},
                                              {"report", "-d", "two", "a"},
                                              {"report", "--discard-cycles=-1", "a"}}) {
    r = exodyad(bad);
    EXPECT_EQ(r.status, 2) << bad.back();
    EXPECT_NE(r.err.find("usage: exodyad report"), std::string::npos) << r.err;
  }
  r = exodyad({"report", (*root_ / "nope").string()});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("nope: not a folder"), std::string::npos) << r.err;

  const auto dir = copy("cli");
  // Options after the operand too, as exodyad(1) allows for every command.
  r = exodyad({"report", "--no-plots", dir.string(), "--discard-cycles", "3"});
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("report: " + (dir / "report").string()), std::string::npos) << r.out;
  // 3 discarded: A's left leg in trial 1 keeps 12 - 3 = 9 cycles, the right 11 - 3 = 8.
  EXPECT_NE(r.out.find("gait cycles (L/R)      A 9/8"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "report" / "mean_abs_diff.png"));
}

}  // namespace
}  // namespace exodyad::analysis
