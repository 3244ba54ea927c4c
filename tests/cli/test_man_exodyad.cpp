// exodyad(1) against the program: every command that `exodyad --help` lists (and the commands
// those list, e.g. `bus dump`) has its `.Ss exodyad <command>` subsection and a SYNOPSIS line,
// every option each `--help` prints is an `.It Fl ...` item of that subsection and no item names
// an option the program lacks, EXIT STATUS lists exactly the statuses of src/cli/command.hpp, and
// SEE ALSO names every other page in man/. The commands come from the binary, not from a list.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cli/man_support.hpp"

namespace exodyad::cli::test {
namespace {

using ::testing::HasSubstr;
using ::testing::IsEmpty;

// ---- what --help prints ----

struct Help {
  std::set<std::string> options;      // "-w", "--hw", ...
  std::vector<std::string> commands;  // the "commands:" block
};

// Options come from the usage paragraph and from the option table ("  -w, --hw FILE",
// "      --imu-bus-a IF"), never from prose, which may name another command's options.
Help parse_help(const std::string& text) {
  Help h;
  static const std::regex long_option(R"((?:^|[^A-Za-z0-9-])(--[A-Za-z][A-Za-z0-9-]*))");
  static const std::regex table_row(
      R"(^\s{1,10}(?:(-[A-Za-z0-9])(?:,\s+(--[A-Za-z][A-Za-z0-9-]*))?|(--[A-Za-z][A-Za-z0-9-]*))(?:\s|$))");
  static const std::regex command(R"(^  ([a-z][a-z0-9-]*)\s{2,}\S)");
  std::istringstream lines(text);
  bool in_usage = false, in_commands = false;
  for (std::string l; std::getline(lines, l);) {
    std::smatch m;
    if (l.rfind("usage:", 0) == 0) in_usage = true;
    if (l.empty()) in_usage = in_commands = false;
    if (in_usage) {
      for (auto it = std::sregex_iterator(l.begin(), l.end(), long_option);
           it != std::sregex_iterator(); ++it)
        h.options.insert((*it)[1]);
    } else if (std::regex_search(l, m, table_row)) {
      for (int g = 1; g <= 3; ++g)
        if (m[g].matched) h.options.insert(m[g]);
    }
    if (l == "commands:") {
      in_commands = true;
    } else if (in_commands && std::regex_search(l, m, command)) {
      h.commands.push_back(m[1]);
    }
  }
  return h;
}

// Command path ("" for exodyad itself, "run", "bus dump") -> its options, for every command the
// binary's help texts reach.
using CommandTree = std::map<std::string, std::set<std::string>>;

void discover(const std::string& path, CommandTree& tree, std::vector<std::string>& errors) {
  const Outcome r =
      shell(std::string(EXODYAD_BINARY_DIR "/src/cli/exodyad ") + path + " --help 2>&1");
  if (r.status != 0) {
    errors.push_back("exodyad " + path + " --help exits with " + std::to_string(r.status));
    return;
  }
  const Help h = parse_help(r.out);
  tree[path] = h.options;
  for (const std::string& c : h.commands) discover(path.empty() ? c : path + " " + c, tree, errors);
}

// ---- what exodyad(1) says ----

struct ManPage {
  std::map<std::string, std::set<std::string>> options;  // command path -> its .It Fl items
  std::set<std::string> synopsis;                        // the .Cm lines of SYNOPSIS
  std::set<int> exit_statuses;                           // the .It N of EXIT STATUS
  std::set<std::string> see_also;                        // "exodyad-hw.5"
};

std::vector<std::string> words(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> w;
  for (std::string s; in >> s;) w.push_back(s);
  return w;
}

ManPage parse_page(const std::string& text) {
  ManPage p;
  std::string sh;
  const std::string* scope = nullptr;  // the command whose options are being read, if any
  std::string scope_name;
  std::istringstream lines(text);
  for (std::string l; std::getline(lines, l);) {
    const std::vector<std::string> w = words(l);
    if (w.empty()) continue;
    if (w[0] == ".Sh") {
      sh = l.substr(4);
      scope_name.clear();
      scope = sh == "DESCRIPTION" ? &scope_name : nullptr;  // before any .Ss: exodyad itself
      if (scope) p.options[""];
    } else if (w[0] == ".Ss") {
      scope = nullptr;
      if (sh == "DESCRIPTION" && w.size() >= 3 && w[1] == "exodyad") {
        scope_name = l.substr(l.find("exodyad") + 8);
        scope = &scope_name;
        p.options[scope_name];
      }
    } else if (w[0] == ".It" && scope != nullptr) {
      for (std::size_t i = 1; i + 1 < w.size(); ++i)
        if (w[i] == "Fl") p.options[*scope].insert("-" + w[i + 1]);
    } else if (w[0] == ".Cm" && sh == "SYNOPSIS") {
      p.synopsis.insert(l.substr(4));
    } else if (w[0] == ".It" && sh == "EXIT STATUS" && w.size() == 2) {
      p.exit_statuses.insert(std::stoi(w[1]));
    } else if (w[0] == ".Xr" && sh == "SEE ALSO" && w.size() >= 3) {
      p.see_also.insert(w[1] + "." + w[2].substr(0, 1));
    }
  }
  return p;
}

// Everything exodyad(1) gets wrong about the commands in `tree`; empty if nothing.
std::vector<std::string> drift(const CommandTree& tree, const ManPage& page) {
  std::vector<std::string> problems;
  for (const auto& [path, options] : tree) {
    const std::string name = path.empty() ? "exodyad" : "exodyad " + path;
    const auto documented = page.options.find(path);
    if (documented == page.options.end()) {
      problems.push_back("no '.Ss " + name + "' under DESCRIPTION");
      continue;
    }
    const std::string sub = path + " ";  // (clang 14 cannot capture a structured binding)
    const bool has_subcommands =
        !path.empty() && std::any_of(tree.begin(), tree.end(),
                                     [&](const auto& t) { return t.first.rfind(sub, 0) == 0; });
    if (!path.empty() && !has_subcommands && page.synopsis.count(path) == 0)
      problems.push_back("SYNOPSIS lacks '.Cm " + path + "'");
    for (const std::string& o : options)
      if (documented->second.count(o) == 0)
        problems.push_back(name + ": " + o + " (printed by --help) is no '.It Fl' item");
    for (const std::string& o : documented->second)
      if (options.count(o) == 0)
        problems.push_back(name + ": documents " + o + ", which --help does not print");
  }
  for (const auto& [path, options] : page.options)
    if (tree.count(path) == 0)
      problems.push_back("'.Ss exodyad " + path + "' documents a command the binary lacks");
  return problems;
}

// The statuses of the ExitStatus enum: `kExitSomething = N,`.
std::set<int> enum_statuses(const std::string& header) {
  std::set<int> s;
  static const std::regex entry(R"(\bkExit\w+\s*=\s*(\d+)\s*,)");
  for (auto it = std::sregex_iterator(header.begin(), header.end(), entry);
       it != std::sregex_iterator(); ++it)
    s.insert(std::stoi((*it)[1]));
  return s;
}

std::string page_text() { return read_text(man_dir() / "exodyad.1"); }

// The binary's commands, discovered once.
const CommandTree& commands() {
  static const CommandTree tree = [] {
    CommandTree t;
    std::vector<std::string> errors;
    discover("", t, errors);
    for (const std::string& e : errors) ADD_FAILURE() << e;
    return t;
  }();
  return tree;
}

std::string without_line(std::string text, const std::string& line) {
  const std::size_t at = text.find("\n" + line + "\n");
  EXPECT_NE(at, std::string::npos) << "exodyad.1 has no line '" << line << "'";
  if (at != std::string::npos) text.erase(at, line.size() + 1);
  return text;
}

TEST(ManExodyad, HelpParser) {
  const Help h = parse_help(
      "usage: exodyad x FILE [--hw FILE]\n         [--in-usage N]\n\ncommands:\n"
      "  dump     print frames\n  send     send frames, see --long-in-prose\n\n"
      "'exodyad run --repl' is another command's option.\n\noptions:\n"
      "  -w, --hw FILE  hardware description (default -x, not an option,\n"
      "                 -y neither, nor --z)\n      --imu-bus-a IF  long only\n"
      "  -q  short only\n  -h, --help     show this help and exit\n");
  EXPECT_EQ(h.options, (std::set<std::string>{"-w", "--hw", "--in-usage", "--imu-bus-a", "-q", "-h",
                                              "--help"}));
  EXPECT_EQ(h.commands, (std::vector<std::string>{"dump", "send"}));
}

TEST(ManExodyad, BinaryHasCommands) {
  // The top level and at least the subcommands this page was written for.
  for (const char* c : {"", "run", "check", "report", "sim", "bus", "bus dump", "bus send"})
    EXPECT_EQ(commands().count(c), 1u) << "exodyad " << c;
  EXPECT_EQ(commands().at("").count("--version"), 1u);
}

TEST(ManExodyad, EveryCommandAndOptionDocumented) {
  EXPECT_THAT(drift(commands(), parse_page(page_text())), IsEmpty());
}

TEST(ManExodyad, ExitStatusesMatchTheEnum) {
  const std::set<int> code = enum_statuses(read_text(EXODYAD_SOURCE_DIR "/src/cli/command.hpp"));
  EXPECT_GE(code.size(), 6u);  // 0 1 2 3 4 130 when the page was written
  EXPECT_EQ(parse_page(page_text()).exit_statuses, code);
}

TEST(ManExodyad, SeeAlsoNamesEveryOtherPage) {
  const ManPage p = parse_page(page_text());
  for (const std::filesystem::path& page : man_pages()) {
    if (page.filename() == "exodyad.1") continue;
    EXPECT_EQ(p.see_also.count(page.filename().string()), 1u) << "SEE ALSO lacks " << page;
  }
}

// "Options may be given before or after the operands": for every command the binary has
// (those with commands of their own take them as their first operand), --help after an operand.
TEST(ManExodyad, OptionsMayFollowTheOperands) {
  ASSERT_NE(page_text().find("\nOptions may be given before or after the operands.\n"),
            std::string::npos);
  const CommandTree& tree = commands();
  for (const auto& command : tree) {
    // A name, not a structured binding: clang 14 (the sanitizer stages') cannot capture those.
    const std::string& path = command.first;
    if (path.empty()) continue;  // exodyad's own options come before its command
    const bool has_commands = std::any_of(tree.begin(), tree.end(), [&](const auto& other) {
      return other.first.rfind(path + " ", 0) == 0;
    });
    if (has_commands) continue;
    const Outcome r =
        shell(std::string(EXODYAD_BINARY_DIR "/src/cli/exodyad ") + path + " x y --help 2>&1");
    EXPECT_EQ(r.status, 0) << "exodyad " << path << " x y --help:\n" << r.out;
    EXPECT_EQ(r.out.rfind("usage: exodyad " + path, 0), 0u)
        << "exodyad " << path << " x y --help:\n"
        << r.out;
  }
}

// The checks can fail: the real page with one thing taken away or added.
TEST(ManExodyad, DetectsARemovedOption) {
  const std::vector<std::string> p =
      drift(commands(), parse_page(without_line(page_text(), ".It Fl f , Fl -fast")));
  EXPECT_THAT(p, ::testing::Contains(HasSubstr("exodyad run: --fast")));
  EXPECT_THAT(p, ::testing::Contains(HasSubstr("exodyad run: -f ")));
}

TEST(ManExodyad, DetectsAMissingSubsection) {
  std::string text = page_text();
  text.replace(text.find(".Ss exodyad bus dump"), 20, ".Ss Dumping frames");
  EXPECT_THAT(drift(commands(), parse_page(text)),
              ::testing::Contains(HasSubstr("no '.Ss exodyad bus dump'")));
}

TEST(ManExodyad, DetectsAnOptionThatDoesNotExist) {
  std::string text = page_text();
  text.insert(text.find(".It Fl -no-display"), ".It Fl -no-such-option\nnothing\n");
  EXPECT_THAT(drift(commands(), parse_page(text)),
              ::testing::Contains(HasSubstr("exodyad run: documents --no-such-option")));
}

TEST(ManExodyad, DetectsExitStatusDrift) {
  EXPECT_EQ(enum_statuses("enum E { kExitOk = 0, kExitA = 7,  // x\n kExitB = 130,\n};"),
            (std::set<int>{0, 7, 130}));
  std::string text = page_text();
  text.insert(text.find(".It 130"), ".It 7\nnot a status\n");  // a status no command has
  EXPECT_NE(parse_page(text).exit_statuses,
            enum_statuses(read_text(EXODYAD_SOURCE_DIR "/src/cli/command.hpp")));
}

TEST(ManExodyad, DetectsAMissingSeeAlso) {
  const ManPage p = parse_page(without_line(page_text(), ".Xr exodyad-logs 5 ,"));
  EXPECT_EQ(p.see_also.count("exodyad-logs.5"), 0u);
  EXPECT_EQ(p.see_also.count("exodyad-hw.5"), 1u);
}

}  // namespace
}  // namespace exodyad::cli::test
