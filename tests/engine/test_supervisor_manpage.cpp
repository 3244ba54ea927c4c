// exodyad-safety(7) holds the same fault table as the code (kFaultTable): every row, in the same
// order, with the same name, levels and sentence, so that the operator's page cannot drift from
// what the supervisor does; the same for the bounds real exos keep (real_exo_bounds()). And the
// page is lint-clean.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "engine/dyad_config.hpp"
#include "engine/supervisor.hpp"

namespace exodyad::engine {
namespace {

const std::string kPage = EXODYAD_SOURCE_DIR "/man/exodyad-safety.7";

struct PageRow {
  std::string name, on_exo, on_dyad, why;
  int line = 0;
};

// The rows of the FAULTS table: ".It Li name Ta 2 Ta 3 Ta sentence".
std::vector<PageRow> page_rows() {
  std::ifstream in(kPage);
  EXPECT_TRUE(in) << kPage;
  std::vector<PageRow> rows;
  std::string l;
  bool in_faults = false;
  for (int n = 1; std::getline(in, l); ++n) {
    if (l.rfind(".Sh ", 0) == 0) in_faults = l == ".Sh FAULTS";
    if (!in_faults || l.rfind(".It Li ", 0) != 0) continue;
    std::vector<std::string> cells;
    std::string rest = l.substr(7);
    for (std::size_t at; (at = rest.find(" Ta ")) != std::string::npos; rest = rest.substr(at + 4))
      cells.push_back(rest.substr(0, at));
    cells.push_back(rest);
    EXPECT_EQ(cells.size(), 4u) << kPage << ":" << n << ": " << l;
    if (cells.size() != 4) continue;
    rows.push_back({cells[0], cells[1], cells[2], cells[3], n});
  }
  return rows;
}

std::string level(Reaction r) { return std::to_string(static_cast<int>(r)); }

TEST(SafetyManPage, FaultTableIsTheCodesTable) {
  const std::vector<PageRow> rows = page_rows();
  ASSERT_EQ(rows.size(), static_cast<std::size_t>(kFaultKinds))
      << kPage << ": the FAULTS table has " << rows.size() << " rows, kFaultTable " << kFaultKinds;
  for (int k = 0; k < kFaultKinds; ++k) {
    const FaultRule& f = kFaultTable[k];
    const PageRow& p = rows[k];
    const std::string at = kPage + ":" + std::to_string(p.line) + ": ";
    EXPECT_EQ(p.name, f.name) << at << "row " << k;
    EXPECT_EQ(p.on_exo, level(f.on_exo)) << at << f.name << ": level on one exo";
    EXPECT_EQ(p.on_dyad, level(f.on_dyad)) << at << f.name << ": level for the dyad";
    EXPECT_EQ(p.why, f.why) << at << f.name << ": the sentence";
  }
}

// The list of REAL EXOSKELETONS: BOUNDS AND OVERRIDES: ".It Cm key Pq bound", then the sentence
// of what a value beyond it turns off, ended by a period. mdoc would read a unit "Nm" on the
// .It line as a macro: the page escapes it ("\&Nm").
TEST(SafetyManPage, RealExoBoundsAreTheCodes) {
  std::ifstream in(kPage);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  struct Row {
    std::string key, bound, why;
    std::size_t line;
  };
  std::vector<Row> rows;
  bool in_section = false;
  for (std::size_t n = 0; n < lines.size(); ++n) {
    const std::string& l = lines[n];
    if (l.rfind(".Sh ", 0) == 0) in_section = l == ".Sh REAL EXOSKELETONS: BOUNDS AND OVERRIDES";
    if (!in_section || l.rfind(".It Cm ", 0) != 0) continue;
    const std::size_t pq = l.find(" Pq ");
    ASSERT_NE(pq, std::string::npos) << kPage << ":" << n + 1 << ": " << l;
    std::string bound = l.substr(pq + 4);
    for (std::size_t at; (at = bound.find("\\&")) != std::string::npos;) bound.erase(at, 2);
    ASSERT_LT(n + 1, lines.size());
    rows.push_back({l.substr(7, pq - 7), bound, lines[n + 1], n + 1});
  }
  const auto bounds = real_exo_bounds();
  ASSERT_EQ(rows.size(), bounds.size()) << kPage << ": the list has " << rows.size()
                                        << " bounds, real_exo_bounds() " << bounds.size();
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const RealExoBound& b = bounds[k];
    const std::string at = kPage + ":" + std::to_string(rows[k].line) + ": ";
    EXPECT_EQ(rows[k].key, (b.per_exo ? "A." : "") + std::string(b.key)) << at << "row " << k;
    EXPECT_EQ(rows[k].bound, b.bound) << at << b.key;
    EXPECT_EQ(rows[k].why, std::string(b.why) + ".") << at << b.key;
  }
}

TEST(SafetyManPage, EveryLevelIsDocumented) {
  std::ifstream in(kPage);
  std::stringstream all;
  all << in.rdbuf();
  for (const char* level : {".It Level 1", ".It Level 2", ".It Level 3"})
    EXPECT_NE(all.str().find(level), std::string::npos) << level;
}

TEST(SafetyManPage, LintClean) {
  const std::string cmd = "mandoc -T lint -W warning " + kPage + " 2>&1";
  const int raw = std::system(cmd.c_str());
  EXPECT_TRUE(WIFEXITED(raw) && WEXITSTATUS(raw) == 0) << "run " << cmd;
}

}  // namespace
}  // namespace exodyad::engine
