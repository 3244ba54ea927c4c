#pragma once
// What the man-page tests share: running a command, reading files, the man/ pages.
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace exodyad::cli::test {

struct Outcome {
  int status = -1;  // exit status; -1 if it did not exit normally
  std::string out;  // stdout (and stderr when the command redirects it)
};

// Runs `command` with /bin/sh and collects its standard output.
inline Outcome shell(const std::string& command) {
  Outcome r;
  FILE* p = popen(command.c_str(), "r");
  if (p == nullptr) return r;
  std::array<char, 4096> buf{};
  for (std::size_t n; (n = std::fread(buf.data(), 1, buf.size(), p)) > 0;) r.out.append(buf.data(), n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

inline std::string read_text(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline std::filesystem::path man_dir() { return std::filesystem::path(EXODYAD_SOURCE_DIR) / "man"; }

// Every page in man/ (the names CMake installs: *.1 ... *.9), sorted.
inline std::vector<std::filesystem::path> man_pages() {
  std::vector<std::filesystem::path> pages;
  for (const auto& e : std::filesystem::directory_iterator(man_dir())) {
    const std::string ext = e.path().extension().string();
    if (e.is_regular_file() && ext.size() == 2 && ext[1] >= '1' && ext[1] <= '9')
      pages.push_back(e.path());
  }
  std::sort(pages.begin(), pages.end());
  return pages;
}

}  // namespace exodyad::cli::test
