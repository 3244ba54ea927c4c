#pragma once
// What `exodyad run` and `exodyad check` share: the hardware description (default: the shipped
// hw/sim-dyad.lua), the dry run of a protocol on the virtual clock, strict number options, and
// the engine-backed run itself (an EngineHost with Ctrl-C / SIGTERM wired to it).
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "hardware/hardware.hpp"
#include "host/engine_host.hpp"
#include "script/protocol_runner.hpp"

namespace exodyad::cli {

// hw/sim-dyad.lua of the installation (or of the source tree of a build not installed).
std::filesystem::path default_hw_file();

// Loads `file` (empty: default_hw_file()) and checks that the engine could start it
// (script::check_startable()); on an error prints it ("file:line: reason") and returns nullopt
// (exit status 3).
std::optional<script::HardwareDescription> load_hw_or_report(const std::string& file);

// Whether the description can run on the real-time loop (script::validate_for_real_time: not
// on the Ipopt solver); if not, prints why ("file:line: reason"; exit status 3).
bool real_time_ready_or_report(const script::HardwareDescription& hw);
// A message on stderr that may quote what a protocol or a description wrote: through
// script::printable(), so no escape sequence reaches the operator's terminal.
void report(const std::string& message);
// A protocol's print(): "[    12.0 s] text" on stdout (at engine time `now`), continuation lines
// indented under the text, control characters escaped.
void print_protocol_line(double now, std::string_view text);

// Strict parsing of option values: the whole text, in range.
bool parse_int(const char* text, long min, long max, long& out);
bool parse_u64(const char* text, std::uint64_t& out);

// The protocol on a VirtualHost with the hardware's limits (prompts answered, print silent):
// nothing moves before this completed.
script::RunResult dry_run(const std::filesystem::path& protocol,
                          const script::HardwareDescription& hw, script::PromptMode prompts);
// The prompts as the checks answer them: what would be asked is answered yes.
script::PromptMode dry_prompts(script::PromptMode prompts);

// check's second pass (cmd_check.cpp): the protocol against the simulated dyad with `hw`'s
// limits and controller settings, stepped clock, a temporary session folder; prints the peak
// commanded torques per trial. An exit status (kExitOk, kExitInvalid, kExitFault, ...).
int simulated_check(const std::string& protocol, const script::HardwareDescription& hw,
                    script::PromptMode prompts, const script::Timeline& timeline);

// While it lives, SIGINT and SIGTERM go to host.interrupt() (the handlers only set flags and call
// the engine's async-signal-safe entries); declare it after the host, so it goes first.
class SignalRoute {
 public:
  explicit SignalRoute(script::EngineHost& host);
  ~SignalRoute();
  SignalRoute(const SignalRoute&) = delete;
  SignalRoute& operator=(const SignalRoute&) = delete;
};

// True if a SIGINT or SIGTERM arrived before a host was there to take it (the run must not
// start).
bool interrupted_early();
// Installs the handlers now (call before anything that takes long; idempotent), and ignores
// SIGPIPE.
void install_signal_handlers();

}  // namespace exodyad::cli
