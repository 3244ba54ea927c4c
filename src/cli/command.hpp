#pragma once
// The subcommands of the exodyad binary. Each lives in its own cmd_*.cpp and
// is listed once in main.cpp's table; only implemented subcommands are listed.
#include <span>

namespace exodyad::cli {

// Exit statuses shared by every subcommand (documented in exodyad(1)).
enum ExitStatus : int {
  kExitOk = 0,
  kExitFailure =
      1,  // environment or hardware: a bus that cannot be opened, a node that does not answer
  kExitUsage = 2,          // command line: unknown option, missing argument
  kExitInvalid = 3,        // invalid input file: a protocol or hardware description that fails its
                           // checks (syntax, unknown key, unit or range, a limit) - nothing moved
                           // (run: also a Lua error mid-trial, after the trial was ramped out)
  kExitFault = 4,          // run: stopped by the safety supervisor (a fault; events.csv says which)
  kExitDiffers = 5,        // probe: the nodes answered, and something differs from the description
  kExitUncalibrated = 6,   // run on real exos: the calibration is missing or too old;
                           // calibrate: a step's measurement refused (a stuck gauge)
  kExitInterrupted = 130,  // run: Ctrl-C or SIGTERM (128 + SIGINT): the coupling was ramped out
                           // and the session closed; a second Ctrl-C safe-stopped both exos
};

struct Command {
  const char* name;
  const char* summary;  // one line for `exodyad --help`
  // argv[0] is the subcommand name; getopt state is reset before the call.
  int (*run)(int argc, char** argv);
};

std::span<const Command> commands();

// Subcommands (one cmd_*.cpp each).
int run_bus(int argc, char** argv);        // cmd_bus.cpp
int run_report(int argc, char** argv);     // cmd_report.cpp
int run_sim(int argc, char** argv);        // cmd_sim.cpp
int run_check(int argc, char** argv);      // cmd_check.cpp
int run_run(int argc, char** argv);        // cmd_run.cpp
int run_repl(int argc, char** argv);       // cmd_repl.cpp
int run_probe(int argc, char** argv);      // cmd_probe.cpp
int run_calibrate(int argc, char** argv);  // cmd_calibrate.cpp

}  // namespace exodyad::cli
