// Hostile input files and strings: what the tool reads is a regular file of bounded size, text
// the session log records is UTF-8, and what a protocol makes the tool print cannot drive the
// terminal. A hardware description's files: tests/hardware/test_hardware_files.cpp.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <string>

#include "script/protocol_runner.hpp"
#include "script/schema.hpp"
#include "script/text.hpp"
#include "script/virtual_host.hpp"
#include "script_test_support.hpp"

namespace exodyad::script {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

RunResult run_file(const fs::path& file) {
  VirtualHost host;
  RunOptions options;
  options.prompts = PromptMode::AssumeYes;
  options.sandbox.print = [](std::string_view) {};
  return run_protocol(file, host, options);
}

#define EXPECT_STARTS(text, prefix) \
  EXPECT_EQ((text).substr(0, std::string(prefix).size()), std::string(prefix)) << (text)

// ---------------------------------------------------------------- text

TEST(Text, Utf8IsValidatedAsRfc3629Says) {
  EXPECT_FALSE(invalid_utf8_at("plain, caf\xc3\xa9, \xe2\x82\xac, \xf0\x9f\x98\x80"));
  EXPECT_EQ(invalid_utf8_at("caf\xe9"), 3u);            // Latin-1
  EXPECT_EQ(invalid_utf8_at("a\xc0\xaf"), 1u);          // overlong '/'
  EXPECT_EQ(invalid_utf8_at("a\xed\xa0\x80"), 1u);      // a surrogate
  EXPECT_EQ(invalid_utf8_at("a\xf4\x90\x80\x80"), 1u);  // above U+10FFFF
  EXPECT_EQ(invalid_utf8_at("ab\xe2\x82"), 2u);         // cut short
}

TEST(Text, PrintableEscapesWhatWouldDriveTheTerminal) {
  // Clear screen, carriage return over a line, an 8-bit CSI, a lone Latin-1 byte.
  EXPECT_EQ(printable("\x1b[2J\rchecks passed\xc2\x9b"
                      "31m caf\xe9"),
            "\\x1b[2J\\x0dchecks passed\\u009b31m caf\\xe9");
  EXPECT_EQ(printable("a\tb\nc", "    "), "a\tb\n    c");
  EXPECT_EQ(printable("caf\xc3\xa9 \xe2\x82\xac"), "caf\xc3\xa9 \xe2\x82\xac");
  EXPECT_EQ(printable(std::string("a\0b", 3)), "a\\x00b");
}

TEST(Text, RecordedStringsAreUtf8WithoutControls) {
  EXPECT_FALSE(unrecordable("two\nlines\tand a tab"));
  EXPECT_EQ(*unrecordable("soft\x1b[2J"), "holds the control character U+001B at offset 4");
  EXPECT_EQ(*unrecordable("caf\xe9"), "not UTF-8 text (byte 0xe9 at offset 3)");
}

TEST(Text, ValuesAndTheirBoundsShowTheirDifference) {
  EXPECT_EQ(detail::format_apart(100.0000001, 100),
            std::make_pair(std::string("100.0000001"), std::string("100")));
  EXPECT_EQ(detail::format_apart(130, 100), std::make_pair(std::string("130"), std::string("100")));
  EXPECT_EQ(detail::format_apart(171.9, 171.88733853924697, 4),
            std::make_pair(std::string("171.9"), std::string("171.89")));
  EXPECT_EQ(detail::format_apart(5, 5), std::make_pair(std::string("5"), std::string("5")));
}

TEST(Text, AnOutOfRangeNumberShowsTheDigitsThatCrossTheBound) {
  test::enter_source_dir();
  TempDir dir;
  const RunResult r = run_file(dir.write("p.lua", "trial{ name = 'a', duration = 86400.00001 }\n"));
  ASSERT_EQ(r.status, RunStatus::Error);
  EXPECT_NE(r.error.find("duration: 86400.00001 s is out of range: must be (0, 86400] s"),
            std::string::npos)
      << r.error;
}

// ---------------------------------------------------------------- protocols

TEST(InputFiles, AFolderGivenAsTheProtocolIsRefused) {
  TempDir dir;
  fs::create_directories(dir.path() / "protocol");
  const RunResult r = run_file(dir.path() / "protocol");
  ASSERT_EQ(r.status, RunStatus::Error);
  EXPECT_STARTS(r.error,
                (dir.path() / "protocol").string() + ": is a folder; give the protocol file");
}

TEST(InputFiles, AFifoOrADeviceIsRefusedWithoutReadingIt) {
  TempDir dir;
  const fs::path fifo = dir.path() / "p.lua";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  for (const fs::path& file : {fifo, fs::path("/dev/zero")}) {
    const RunResult r = run_file(file);
    ASSERT_EQ(r.status, RunStatus::Error);
    EXPECT_NE(r.error.find(": is not a regular file (a FIFO, a socket or a device); the protocol "
                           "must be a file"),
              std::string::npos)
        << r.error;
  }
}

TEST(InputFiles, AFileLargerThanOneMebibyteIsRefused) {
  TempDir dir;
  const fs::path file = dir.write("p.lua", "-- " + std::string(1 << 20, 'x') + "\n");
  const RunResult r = run_file(file);
  ASSERT_EQ(r.status, RunStatus::Error);
  EXPECT_STARTS(r.error, file.string() + ": the protocol is larger than 1.0 MiB");
  // An included file is held to the same.
  dir.write("q.lua", "include('p.lua')\n");
  const RunResult inc = run_file(dir.path() / "q.lua");
  EXPECT_NE(inc.error.find("the included file is larger than 1.0 MiB"), std::string::npos)
      << inc.error;
}

TEST(InputFiles, AFileNameThatIsNotUtf8IsRefused) {
  TempDir dir;
  const fs::path file = dir.write("caf\xe9.lua", "trial{ name = 'a', duration = 1 }\n");
  const RunResult r = run_file(file);
  ASSERT_EQ(r.status, RunStatus::Error);
  EXPECT_NE(r.error.find("caf\\xe9.lua: the file's name is not UTF-8: rename the file"),
            std::string::npos)
      << r.error;
}

TEST(InputFiles, APromptLongerThanTheLogKeepsIsRefused) {
  TempDir dir;
  const RunResult ok = run_file(dir.write("ok.lua", "prompt(string.rep('x', 191))\n"));
  EXPECT_EQ(ok.status, RunStatus::Completed) << ok.error;
  const RunResult r = run_file(dir.write("p.lua", "prompt(string.rep('x', 192))\n"));
  EXPECT_NE(r.error.find("prompt(text): the text has 192 bytes; the session log keeps at most "
                         "191 bytes"),
            std::string::npos)
      << r.error;
}

}  // namespace
}  // namespace exodyad::script
