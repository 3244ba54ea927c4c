// exodyad report SESSION_DIR [--discard-cycles N] [--no-plots]: the paper's metrics and figures
// of a session folder, from its files alone (analysis/report.hpp).
#include <getopt.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "analysis/report.hpp"
#include "cli/command.hpp"

namespace exodyad::cli {
namespace {

constexpr const char* kReportUsage =
    "usage: exodyad report SESSION_DIR [--discard-cycles N] [--no-plots]\n"
    "\n"
    "Analyse a session folder (session.json and the trial CSV files) and write\n"
    "SESSION_DIR/report/: metrics.csv, metrics.txt and PNG + SVG figures made with\n"
    "gnuplot (joint angles over the gait cycle, mean absolute angle differences,\n"
    "desired vs measured interaction torque, unidirectional asymmetry, task-space\n"
    "ankle height, synchrony, the loop's timing). Prints where the report went, the\n"
    "loop's timing and the metrics table.\n"
    "\n"
    "options:\n"
    "  -d, --discard-cycles N  gait cycles dropped at the start of each leg's\n"
    "                          trial (default 2, as in the paper; N >= 0)\n"
    "  -n, --no-plots          write the metrics only (no gnuplot needed)\n"
    "  -h, --help              show this help and exit\n"
    "\n"
    "A number that cannot be computed reads n/a, with the reason. A trial CSV that\n"
    "holds another number of rows than session.json records is warned about.\n"
    "\n"
    "exit status: 0 report complete; 1 not a session folder, a trial that could not\n"
    "be analysed or has missing rows (the others are still reported) or a plot that\n"
    "failed; 2 usage.\n";

int usage_error(const std::string& message) {
  std::fprintf(stderr, "exodyad report: %s\n%s", message.c_str(), kReportUsage);
  return kExitUsage;
}

}  // namespace

int run_report(int argc, char** argv) {
  static const option kLong[] = {
      {"discard-cycles", required_argument, nullptr, 'd'},
      {"no-plots", no_argument, nullptr, 'n'},
      {"help", no_argument, nullptr, 'h'},
      {nullptr, 0, nullptr, 0},
  };
  analysis::ReportOptions options;
  int c;
  while ((c = getopt_long(argc, argv, "d:nh", kLong, nullptr)) != -1) {
    switch (c) {
      case 'd': {
        char* end = nullptr;
        errno = 0;
        const long n = std::strtol(optarg, &end, 10);
        if (errno != 0 || end == optarg || *end != '\0' || n < 0 || n > 1000)
          return usage_error(std::string("--discard-cycles: expected a whole number 0..1000, "
                                         "got '") +
                             optarg + "'");
        options.analysis.discard_cycles = static_cast<int>(n);
        break;
      }
      case 'n':
        options.plots = false;
        break;
      case 'h':
        std::fputs(kReportUsage, stdout);
        return kExitOk;
      default:
        std::fputs(kReportUsage, stderr);
        return kExitUsage;
    }
  }
  if (optind >= argc) return usage_error("missing SESSION_DIR");
  if (argc - optind > 1) return usage_error("exactly one SESSION_DIR expected");
  const std::string dir = argv[optind];

  analysis::Report report;
  try {
    report = analysis::make_report(dir, options);
  } catch (const analysis::SessionError& e) {
    std::fprintf(stderr, "exodyad report: %s\n", e.what());
    return kExitFailure;
  }
  std::printf("report: %s\n", report.dir.c_str());
  std::fputs(analysis::metrics_text(report).c_str(), stdout);
  for (const analysis::TrialOutcome& t : report.trials) {
    for (const std::string& w : t.warnings)
      std::fprintf(stderr, "exodyad report: warning: %s\n", w.c_str());
    if (!t.metrics) std::fprintf(stderr, "exodyad report: %s\n", t.error.c_str());
  }
  for (const std::string& e : report.plots.errors)
    std::fprintf(stderr, "exodyad report: plot %s\n", e.c_str());
  if (options.plots)
    std::printf("\n%zu figure files in %s\n", report.plots.files.size(), report.dir.c_str());
  return report.complete() ? kExitOk : kExitFailure;
}

}  // namespace exodyad::cli
