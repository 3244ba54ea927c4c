#include "repl/repl_commands.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>

#include "script/errors.hpp"

namespace exodyad::script {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

bool word_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

// Splits on blanks.
std::vector<std::string_view> tokens(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    std::size_t j = i;
    while (j < s.size() && !std::isspace(static_cast<unsigned char>(s[j]))) ++j;
    if (j > i) out.push_back(s.substr(i, j - i));
    i = j;
  }
  return out;
}

constexpr const char* kSetUsage =
    "usage: set KEY VALUE (e.g. set hip.K 40, set direction b_follows_a; 'keys' lists the keys)";

}  // namespace

std::optional<double> parse_number(std::string_view text) {
  const std::string s(trim(text));
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size()) return std::nullopt;
  return v;
}

ReplCommand parse_repl_command(std::string_view line) {
  const std::string_view s = trim(line);
  std::size_t n = 0;
  while (n < s.size() && word_char(s[n])) ++n;
  const std::string_view word = s.substr(0, n);
  const std::string_view rest = s.substr(n);
  const std::string_view args = trim(rest);
  ReplCommand c;
  struct Bare {
    const char* word;
    ReplCommandKind kind;
  };
  static constexpr Bare kBare[] = {
      {"help", ReplCommandKind::kHelp},   {"keys", ReplCommandKind::kKeys},
      {"state", ReplCommandKind::kState}, {"coupling", ReplCommandKind::kCoupling},
      {"off", ReplCommandKind::kOff},     {"clear", ReplCommandKind::kClear},
      {"quit", ReplCommandKind::kQuit},   {"exit", ReplCommandKind::kQuit},
  };
  for (const Bare& b : kBare)
    if (word == b.word && args.empty()) c.kind = b.kind;
  if (c.kind != ReplCommandKind::kLua) return c;

  // `set KEY VALUE` and `mark TEXT`: the word, a blank, then anything that does not continue a
  // Lua expression (a call, an index, an assignment).
  const bool command_form = !rest.empty() && std::isspace(static_cast<unsigned char>(rest[0])) &&
                            !args.empty() && args[0] != '(' && args[0] != '{' && args[0] != '"' &&
                            args[0] != '\'' && args[0] != '=' && args[0] != '[';
  if (word == "set") {
    if (args.empty()) throw ScriptError("", kSetUsage);
    if (!command_form) return c;
    std::vector<std::string_view> t = tokens(args);
    if (t.size() == 3 && t[1] == "=") t.erase(t.begin() + 1);
    if (t.size() == 1 && t[0].find('=') != std::string_view::npos) {  // set hip.K=40
      const std::string_view one = t[0];
      const std::size_t eq = one.find('=');
      t = {one.substr(0, eq), one.substr(eq + 1)};
    }
    if (t.size() != 2 || t[0].empty() || t[1].empty()) throw ScriptError("", kSetUsage);
    c.kind = ReplCommandKind::kSet;
    c.key = std::string(t[0]);
    c.value = std::string(t[1]);
    return c;
  }
  if (word == "mark") {
    if (args.empty()) throw ScriptError("", "usage: mark TEXT (an event in the session's log)");
    if (!command_form) return c;
    c.kind = ReplCommandKind::kMark;
    c.value = std::string(args);
    return c;
  }
  return c;
}

const std::vector<ReplCommandDoc>& repl_command_docs() {
  static const std::vector<ReplCommandDoc> docs = {
      {"help", "this list"},
      {"state",
       "the live state: time, trial, torque, faults; per user gait, dead-man switch and e-stop, "
       "joint angles, interaction torques, applied coupling gains"},
      {"coupling", "the coupling's target (therapists' units), its ramp and the limits"},
      {"set KEY VALUE",
       "change one coupling value (Lua: set(\"hip.K\", 40)): checked against the limits and "
       "the step rule, ramped, logged"},
      {"keys", "the keys set accepts, with their units"},
      {"off", "ramp the coupling to none (transparency); never refused by the step rule"},
      {"mark TEXT", "an event in the session's log (Lua: mark(\"text\"))"},
      {"clear",
       "clear the latched faults (exodyad-safety(7), RECOVERY): refused, with the reason, while "
       "a cause holds (a dead-man switch released, an e-stop pressed, ...); logged"},
      {"quit", "end the session: coupling ramped out, torque off, log closed (also exit, Ctrl-D)"},
      {"LUA",
       "any Lua: a bare expression prints its value (now(), state().A.angles_deg); unfinished "
       "input continues on the '>>' prompt"},
  };
  return docs;
}

std::string command_help_text() {
  constexpr std::size_t kIndent = 18, kWidth = 79;
  std::string out;
  for (const ReplCommandDoc& d : repl_command_docs()) {
    std::string line = "  " + std::string(d.usage);
    line.resize(std::max(line.size() + 1, kIndent), ' ');
    for (std::string_view word : tokens(d.doc)) {
      if (line.size() + word.size() > kWidth && line.size() > kIndent) {
        line.pop_back();  // the blank after the last word
        out += line + "\n";
        line = std::string(kIndent, ' ');
      }
      line += std::string(word) + " ";
    }
    line.pop_back();
    out += line + "\n";
  }
  return out;
}

std::vector<std::string> repl_command_words() {
  return {"help", "state", "coupling", "set", "keys", "off", "mark", "clear", "quit", "exit"};
}

}  // namespace exodyad::script
