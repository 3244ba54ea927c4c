// exodyad: command-line entry point. Global options first, then a subcommand
// with its own options (`exodyad [--version] [--help] COMMAND [ARGS]`).
#include <getopt.h>

#include <array>
#include <cstdio>
#include <cstring>
#include <string_view>

#include "cli/command.hpp"
#include "version.hpp"

namespace exodyad::cli {
namespace {

// Only implemented subcommands are listed.
constexpr std::array<Command, 8> kCommands{{
    {"bus", "CAN bring-up: dump and send frames (candump/cansend syntax)", run_bus},
    {"calibrate", "calibrate the exos' strain gauges, IMU and encoders into a calibration file",
     run_calibrate},
    {"check", "check a protocol on a virtual clock and print its timeline", run_check},
    {"probe", "read-only commissioning scan of the exos' nodes against the description", run_probe},
    {"repl", "interactive Lua prompt on the running dyad: watch and change the coupling", run_repl},
    {"report", "metrics and figures of a session folder (the paper's analysis)", run_report},
    {"run", "run a protocol on the dyad (the simulated one by default) into a session folder",
     run_run},
    {"sim", "the simulated dyad as CANopen nodes on CAN buses, in real time", run_sim},
}};

void print_usage(std::FILE* out) {
  std::fprintf(out,
               "usage: exodyad [--help] [--version] COMMAND [ARGS...]\n"
               "\n"
               "Virtual physical coupling of two lower-limb exoskeletons.\n"
               "\n"
               "commands:\n");
  for (const Command& c : kCommands) std::fprintf(out, "  %-10s %s\n", c.name, c.summary);
  std::fprintf(out,
               "\n"
               "options:\n"
               "  -h, --help     show this help and exit\n"
               "  -V, --version  show the version and exit\n"
               "\n"
               "Run 'exodyad COMMAND --help' for a command's options; see exodyad(1).\n");
}

}  // namespace

std::span<const Command> commands() { return kCommands; }

}  // namespace exodyad::cli

int main(int argc, char** argv) {
  using namespace exodyad::cli;
  static const option kLong[] = {
      {"help", no_argument, nullptr, 'h'},
      {"version", no_argument, nullptr, 'V'},
      {nullptr, 0, nullptr, 0},
  };
  // '+': stop at the first non-option, which is the subcommand.
  int c;
  while ((c = getopt_long(argc, argv, "+hV", kLong, nullptr)) != -1) {
    switch (c) {
      case 'h':
        print_usage(stdout);
        return kExitOk;
      case 'V':
        std::printf("exodyad %s\n", exodyad::kVersion);
        return kExitOk;
      default:
        print_usage(stderr);
        return kExitUsage;
    }
  }
  if (optind >= argc) {
    std::fprintf(stderr, "exodyad: missing command\n");
    print_usage(stderr);
    return kExitUsage;
  }
  const std::string_view name = argv[optind];
  for (const Command& cmd : commands()) {
    if (name == cmd.name) {
      const int sub_argc = argc - optind;
      char** sub_argv = argv + optind;
      optind = 0;  // glibc: 0 re-initialises getopt for the subcommand's own parse
      return cmd.run(sub_argc, sub_argv);
    }
  }
  std::fprintf(stderr, "exodyad: unknown command '%s'\n", argv[optind]);
  print_usage(stderr);
  return kExitUsage;
}
