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
  for (std::size_t n; (n = std::fread(buf.data(), 1, buf.size(), p)) > 0;)
    r.out.append(buf.data(), n);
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

// The page as a reader sees it: mandoc's ASCII rendering without the overstrike of bold and
// underline, one line per output line (wide enough that no item wraps).
inline std::string rendered_page(const std::filesystem::path& page) {
  const Outcome r = shell("mandoc -T ascii -O width=400 '" + page.string() + "' 2>/dev/null");
  std::string plain;
  for (std::size_t i = 0; i < r.out.size(); ++i) {
    if (i + 1 < r.out.size() && r.out[i + 1] == '\b') {
      ++i;  // "c\bc" (bold) and "_\bc" (underline) show as c
      continue;
    }
    plain += r.out[i];
  }
  return plain;
}

// The rendered lines, leading blanks removed.
inline std::vector<std::string> rendered_lines(const std::filesystem::path& page) {
  std::vector<std::string> lines;
  std::istringstream in(rendered_page(page));
  for (std::string l; std::getline(in, l);) {
    const std::size_t start = l.find_first_not_of(' ');
    lines.push_back(start == std::string::npos ? "" : l.substr(start));
  }
  return lines;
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
