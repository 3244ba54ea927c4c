// Every page in man/ is clean under `mandoc -T lint -W warning` (no message at all) and renders.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "cli/man_support.hpp"

namespace exodyad::cli::test {
namespace {

Outcome lint(const std::filesystem::path& page) {
  return shell("mandoc -T lint -W warning '" + page.string() + "' 2>&1");
}

TEST(ManLint, ThereArePages) {
  // exodyad(1) and its four companion pages at least; an empty glob would pass everything.
  EXPECT_GE(man_pages().size(), 5u);
  EXPECT_TRUE(std::filesystem::is_regular_file(man_dir() / "exodyad.1"));
}

TEST(ManLint, EveryPageIsWarningFree) {
  for (const std::filesystem::path& page : man_pages()) {
    const Outcome r = lint(page);
    EXPECT_EQ(r.status, 0) << page.filename() << ": mandoc -T lint -W warning failed (is mandoc, "
                           << "from scripts/setup, installed?)\n"
                           << r.out;
    EXPECT_EQ(r.out, "") << page.filename() << ":\n" << r.out;
  }
}

TEST(ManLint, EveryPageRenders) {
  for (const std::filesystem::path& page : man_pages()) {
    // Markdown: plain text without the terminal's overstrike bold.
    const Outcome r = shell("mandoc -T markdown '" + page.string() + "' 2>/dev/null");
    EXPECT_EQ(r.status, 0) << page.filename();
    EXPECT_NE(r.out.find("# NAME"), std::string::npos) << page.filename() << " renders no NAME";
  }
}

// The lint can fail: a page with a misspelt macro and an empty list gets messages.
TEST(ManLint, FlagsABrokenPage) {
  const std::filesystem::path bad = std::filesystem::temp_directory_path() /
                                    ("exodyad-lint-" + std::to_string(::getpid()) + ".1");
  {
    std::ofstream out(bad);
    out << ".Dd December 14, 2026\n.Dt BROKEN 1\n.Os\n.Sh NAME\n.Nm broken\n.Nd a test\n"
           ".Sh DESCRIPTION\n.Xx unknown macro\n.Bl -tag -width Ds\n.El\n";
  }
  const Outcome r = lint(bad);
  std::filesystem::remove(bad);
  EXPECT_NE(r.out, "");
}

}  // namespace
}  // namespace exodyad::cli::test
