// exodyad-protocol(5) and exodyad-hw(5) against the code: lint-clean, and every protocol
// function, every key the schemas accept (with its unit) and every sandbox global documented.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "cli/man_support.hpp"
#include "hardware/hardware.hpp"
#include "hardware/user_profiles.hpp"
#include "script/coupling_spec.hpp"
#include "script/protocol_runner.hpp"
#include "script/sandbox.hpp"
#include "script/script_test_support.hpp"

namespace exodyad::script {
namespace {

std::vector<std::string> lines_of(const std::string& page) {
  std::ifstream in(std::string(EXODYAD_SOURCE_DIR) + "/man/" + page);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

// The `.It Cm key ...` items of each `.Ss` subsection (keyed by the title's first word) and the
// `.It Fn name ...` / `.It Ic name ...` items anywhere. An item's line is its head as mandoc
// renders it ("limits.motor_torque.hip (Nm, (0, 500], default 70 Nm)"), which is what a reader
// sees: a unit that mdoc parsed as a macro is missing there.
struct Page {
  std::map<std::string, std::map<std::string, std::string>> keys;  // section -> key -> head
  std::set<std::string> functions;
  std::map<std::string, std::string> sh_text;  // .Sh title -> its text
};

Page parse(const std::string& name) {
  Page p;
  std::string ss, sh;
  // Items render in source order: each key's head is the next rendered line that starts with it.
  const std::vector<std::string> rendered =
      cli::test::rendered_lines(std::string(EXODYAD_SOURCE_DIR) + "/man/" + name);
  std::size_t cursor = 0;
  const auto head_of = [&](const std::string& key) {
    for (std::size_t i = cursor; i < rendered.size(); ++i) {
      const std::string& l = rendered[i];
      if (l.rfind(key, 0) == 0 &&
          (l.size() == key.size() || l[key.size()] == ' ' || l[key.size()] == ',')) {
        cursor = i + 1;
        return l;
      }
    }
    return std::string("(not rendered)");
  };
  for (const std::string& l : lines_of(name)) {
    if (l.rfind(".Sh ", 0) == 0) {
      sh = l.substr(4);
      ss.clear();
    } else if (l.rfind(".Ss ", 0) == 0) {
      ss =
          l.substr(4, l.find(' ', 4) == std::string::npos ? std::string::npos : l.find(' ', 4) - 4);
    }
    p.sh_text[sh] += l + "\n";
    std::istringstream words(l);
    std::string it, macro, item;
    words >> it >> macro >> item;
    if (it != ".It") continue;
    if (macro == "Cm") p.keys[ss][item] = head_of(item);
    if (macro == "Fn" || macro == "Ic") p.functions.insert(item);
  }
  return p;
}

TEST(ManPages, LintClean) {
  for (const char* page : {"exodyad-protocol.5", "exodyad-hw.5"}) {
    const std::string cmd = "mandoc -T lint -W warning " + std::string(EXODYAD_SOURCE_DIR) +
                            "/man/" + page + " >/dev/null 2>&1";
    const int raw = std::system(cmd.c_str());
    EXPECT_TRUE(WIFEXITED(raw) && WEXITSTATUS(raw) == 0) << page << ": run " << cmd;
  }
}

void expect_documented(const Page& page, const std::string& section,
                       const std::vector<FieldDoc>& fields) {
  const auto s = page.keys.find(section);
  ASSERT_NE(s, page.keys.end()) << "no .Ss " << section;
  for (const FieldDoc& f : fields) {
    const auto k = s->second.find(f.path);
    if (k == s->second.end()) {
      ADD_FAILURE() << ".Ss " << section << " lacks .It Cm " << f.path << " (" << f.doc << ")";
      continue;
    }
    if (!f.unit.empty() && f.unit != "cycles") {
      EXPECT_NE(k->second.find("(" + f.unit), std::string::npos)
          << section << ": " << f.path << " renders without its unit " << f.unit << ": "
          << k->second;
      // A number as the default shows its unit too ("default 70 Nm").
      const std::size_t at = k->second.find("default ");
      std::size_t end = at == std::string::npos ? at : at + 8;
      const std::string_view number = "0123456789.-e+";                // 70, -0.5, 1e+06
      if (end < k->second.size() && number.find(k->second[end]) < 11)  // a digit, '.' or '-'
        while (end < k->second.size() && number.find(k->second[end]) != std::string_view::npos)
          ++end;
      if (at != std::string::npos && end > at + 8) {
        EXPECT_EQ(k->second.compare(end, f.unit.size() + 1, " " + f.unit), 0)
            << section << ": " << f.path << " renders its default without its unit " << f.unit
            << ": " << k->second;
      }
    }
  }
  // And nothing documented that the code does not accept.
  for (const auto& [key, line] : s->second) {
    bool known = false;
    for (const FieldDoc& f : fields) known = known || f.path == key;
    EXPECT_TRUE(known) << ".Ss " << section << " documents " << key
                       << ", which the code does not accept";
  }
}

TEST(ManPages, ProtocolPageDocumentsEveryFunctionAndKey) {
  const Page p = parse("exodyad-protocol.5");
  for (const FunctionDoc& f : protocol_functions())
    EXPECT_TRUE(p.functions.count(f.name)) << "no .It Fn " << f.name;
  expect_documented(p, "protocol", protocol_fields());
  expect_documented(p, "trial", trial_fields());
  for (const ConstructorDoc& c : coupling_constructor_docs())
    if (!c.fields.empty()) expect_documented(p, c.name, c.fields);
  // state(): the keys the scheduler test checks state() against.
  std::vector<FieldDoc> state;
  for (const char* k :
       {"time", "trial", "trial_time", "faults", "A", "B", "contact", "stance_factor", "dead_man",
        "estop", "heel_strikes", "angles_deg", "interaction_rms", "coupling"})
    state.push_back(FieldDoc{k, "", "", "", "", ""});
  expect_documented(p, "state", state);
}

TEST(ManPages, ProtocolPageNamesEverySandboxGlobal) {
  const Page p = parse("exodyad-protocol.5");
  const auto sandbox = p.sh_text.find("SANDBOX");
  ASSERT_NE(sandbox, p.sh_text.end());
  Sandbox sb(".", {});
  std::set<std::string> api;
  for (const FunctionDoc& f : protocol_functions()) api.insert(f.name);
  for (const std::string& g : sb.global_names()) {
    if (api.count(g)) continue;
    EXPECT_NE(sandbox->second.find(g), std::string::npos) << "SANDBOX does not mention " << g;
  }
}

// Every key with a bound of real exos says it where exodyad-hw(5) documents the key.
TEST(ManPages, HardwarePageGivesEveryRealExoBound) {
  const std::vector<std::string> lines = lines_of("exodyad-hw.5");
  for (const engine::RealExoBound& b : engine::real_exo_bounds()) {
    const std::string key = (b.per_exo ? "A." : "") + std::string(b.key);
    std::string item;
    bool in = false;
    for (const std::string& l : lines) {
      if (l.rfind(".It ", 0) == 0) in = l.rfind(".It Cm " + key + " ", 0) == 0;
      if (in) item += l + "\n";
    }
    ASSERT_FALSE(item.empty()) << "exodyad-hw.5 lacks .It Cm " << key;
    EXPECT_NE(item.find(std::string("Real exos: ") + b.bound + ", unless overridden."),
              std::string::npos)
        << key << ":\n"
        << item;
  }
}

TEST(ManPages, HardwarePageDocumentsEveryKey) {
  const Page p = parse("exodyad-hw.5");
  expect_documented(p, "Keys", hardware_fields());
  expect_documented(p, "User", user_profile_schema().fields());
}

}  // namespace
}  // namespace exodyad::script
