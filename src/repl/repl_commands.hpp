#pragma once
// The REPL's command vocabulary: a few words for the common cases on top of Lua. A
// line is a command only when it is exactly one of these forms; anything else is Lua (so
// `state().A.angles_deg` or `set("hip.K", 40)` are Lua, and `state` alone is the command).
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace exodyad::script {

enum class ReplCommandKind : std::uint8_t {
  kLua,       // not a command: the text is Lua
  kHelp,      // help
  kKeys,      // keys
  kState,     // state
  kCoupling,  // coupling
  kSet,       // set KEY VALUE (also set KEY = VALUE)
  kOff,       // off
  kMark,      // mark TEXT
  kClear,     // clear
  kQuit,      // quit, exit
};

struct ReplCommand {
  ReplCommandKind kind = ReplCommandKind::kLua;
  std::string key;    // kSet: "hip.K"
  std::string value;  // kSet: "40" or "b_follows_a"; kMark: the label
};

// The command a line is, or kLua. Throws ScriptError("", "usage: set KEY VALUE ...") for a
// command word followed by arguments it does not take in the vocabulary's form and that are not
// Lua either (e.g. "set hip.K").
ReplCommand parse_repl_command(std::string_view line);

// A number as the REPL reads a value: the whole text (a decimal or Lua-like number), or nullopt.
std::optional<double> parse_number(std::string_view text);

struct ReplCommandDoc {
  const char* usage;  // "set KEY VALUE"
  const char* doc;    // one line
};
// The vocabulary, one entry per command, in help order (help, --help and the man page).
const std::vector<ReplCommandDoc>& repl_command_docs();
// The vocabulary as help and --help print it: "  usage   doc", the doc wrapped at 79 columns.
std::string command_help_text();
// The command words, for completion.
std::vector<std::string> repl_command_words();

}  // namespace exodyad::script
