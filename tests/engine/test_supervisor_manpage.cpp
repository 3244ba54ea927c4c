// exodyad-safety(7) holds the same fault table as the code (kFaultTable): every row, in the same
// order, with the same name, levels and sentence, so that the operator's page cannot drift from
// what the supervisor does. And the page is lint-clean.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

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
      << kPage << ": the FAULTS table has " << rows.size() << " rows, kFaultTable "
      << kFaultKinds;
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
