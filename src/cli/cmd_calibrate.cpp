// exodyad calibrate: the calibration steps (script::calibrate, host/calibrator.hpp) on the
// description's exos, and the calibration file beside the description that run and check use.
#include <getopt.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "cli/command.hpp"
#include "cli/run_support.hpp"
#include "host/calibrator.hpp"

namespace exodyad::cli {
namespace {

constexpr const char* kCalibrateUsage =
    "usage: exodyad calibrate --hw FILE [--exo A|B] [--window S] [--yes] strain|imu|home|all\n"
    "\n"
    "Calibrate the description's exos, torque off throughout, and write the results with\n"
    "the nodes' serial numbers (0x1018:04) and the date into the calibration file beside the\n"
    "description (hw/lab.lua: hw/lab.calibration.lua), which run and check use; run on real\n"
    "exos refuses a missing one, one of other devices or one older than calibration_max_age.\n"
    "The engine starts up as for a run, then each step prompts for the posture it needs:\n"
    "  strain  the exos unloaded and hanging: strain-gauge offsets (a stuck gauge is refused)\n"
    "  imu     the backpack upright: the IMU's pitch offset\n"
    "  home    the exo held in its home_posture: the drives' encoder offsets\n"
    "  all     the three in this order\n"
    "\n"
    "options:\n"
    "  -w, --hw FILE     hardware description (required)\n"
    "  -e, --exo A|B     only this exo (default: both; the file keeps the other's results)\n"
    "  -t, --window S    the IMU and the encoders are averaged over S s, 0.5..60 (default 2)\n"
    "  -y, --yes         answer every prompt yes (nothing moves: torque stays off)\n"
    "  -h, --help        show this help and exit\n"
    "\n"
    "exit status: 0 the file was written, 1 start-up, the buses or the file failed, 2 usage\n"
    "error, 3 invalid description or calibration file, 6 a step refused (a stuck gauge, no\n"
    "reading), 130 a prompt not answered yes or Ctrl-C; nothing is written unless 0.\n";

int usage_error(const std::string& message) {
  std::fprintf(stderr, "exodyad calibrate: %s\n", message.c_str());
  std::fputs(kCalibrateUsage, stderr);
  return kExitUsage;
}

}  // namespace

int run_calibrate(int argc, char** argv) {
  static const option kLong[] = {
      {"hw", required_argument, nullptr, 'w'},     {"exo", required_argument, nullptr, 'e'},
      {"window", required_argument, nullptr, 't'}, {"yes", no_argument, nullptr, 'y'},
      {"help", no_argument, nullptr, 'h'},         {nullptr, 0, nullptr, 0},
  };
  std::string hw_file;
  script::CalibrateOptions o;
  int c;
  opterr = 0;
  while ((c = getopt_long(argc, argv, ":w:e:t:yh", kLong, nullptr)) != -1) {
    switch (c) {
      case 'w':
        hw_file = optarg;
        break;
      case 'e':
        if (std::string(optarg) != "A" && std::string(optarg) != "B")
          return usage_error(std::string("--exo: must be A or B, got '") + optarg + "'");
        o.exo = optarg[0] == 'A' ? 0 : 1;
        break;
      case 't': {
        char* end = nullptr;
        o.window = std::strtod(optarg, &end);
        if (end == optarg || *end != '\0' || !(o.window >= 0.5 && o.window <= 60))
          return usage_error(std::string("--window: must be 0.5..60 s, got '") + optarg + "'");
        break;
      }
      case 'y':
        o.yes = true;
        break;
      case 'h':
        std::fputs(kCalibrateUsage, stdout);
        return kExitOk;
      case ':':
        return usage_error(std::string("option ") + argv[optind - 1] + " needs an argument");
      default:
        return usage_error(std::string("unknown option '") + argv[optind - 1] + "'");
    }
  }
  if (hw_file.empty()) return usage_error("--hw FILE is required (the calibration goes beside it)");
  if (optind >= argc) return usage_error("missing the step: strain, imu, home or all");
  if (argc - optind > 1) return usage_error("exactly one step expected");
  const std::string step = argv[optind];
  using S = script::CalibrationStep;
  if (step == "all") {
    o.steps = {S::Strain, S::Imu, S::Home};
  } else {
    for (S s : script::kCalibrationSteps)
      if (step == script::to_string(s)) o.steps = {s};
    if (o.steps.empty())
      return usage_error("unknown step '" + step + "': strain, imu, home or all");
  }

  install_signal_handlers();
  std::optional<script::HardwareDescription> hw = load_hw_or_report(hw_file);
  if (!hw) return kExitInvalid;
  o.input_fd = STDIN_FILENO;
  const script::CalibrateOutcome r = script::calibrate(*hw, hw_file, o);
  using St = script::CalibrateOutcome::Status;
  switch (r.status) {
    case St::kWritten:
      std::printf("%s\n", r.message.c_str());
      return kExitOk;
    case St::kRefused:
      std::fprintf(stderr, "exodyad calibrate: %s\n", r.message.c_str());
      return kExitUncalibrated;
    case St::kDeclined:
      std::fprintf(stderr, "exodyad calibrate: %s\n", r.message.c_str());
      return kExitInterrupted;
    case St::kFailed:
      break;
  }
  std::fprintf(stderr, "exodyad calibrate: %s\n", r.message.c_str());
  return kExitFailure;
}

}  // namespace exodyad::cli
