#include "repl/repl_line_reader.hpp"

#include <poll.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>

// libedit's readline emulation (Debian's libedit-dev).
#include <editline/readline.h>

namespace exodyad::script {
namespace {

int timeout_ms(double seconds) {
  return static_cast<int>(std::clamp(seconds, 0.0, 3600.0) * 1000.0 + 0.5);
}

// True if fd has input (or hung up) within `ms`; false on a timeout or a signal.
bool wait_readable(int fd, int ms) {
  pollfd p{fd, POLLIN, 0};
  const int r = ::poll(&p, 1, ms);
  return r > 0;
}

class PlainLineReader final : public LineReader {
 public:
  explicit PlainLineReader(const LineReaderOptions& o) : fd_(o.fd), out_(o.out) {}

  void start_line(const std::string& prompt) override { out() << prompt << std::flush; }
  bool poll(double timeout, std::vector<std::string>& lines) override {
    if (take_line(lines)) return true;
    if (eof_) return false;
    if (!wait_readable(fd_, timeout_ms(timeout))) return true;
    char buf[4096];
    const ssize_t n = ::read(fd_, buf, sizeof buf);
    if (n < 0) return errno == EINTR || errno == EAGAIN;
    if (n == 0) {
      eof_ = true;
      if (!partial_.empty()) {  // a last line without its newline
        lines.push_back(partial_);
        partial_.clear();
        return true;
      }
      return false;
    }
    partial_.append(buf, static_cast<std::size_t>(n));
    take_line(lines);
    return true;
  }
  void discard_line() override { out() << "\n"; }
  void remember(const std::string&) override {}
  bool terminal() const override { return false; }

 private:
  std::ostream& out() { return out_ ? *out_ : std::cout; }
  // One complete line per call, like the terminal's reader: the caller prompts between them.
  bool take_line(std::vector<std::string>& lines) {
    const std::size_t nl = partial_.find('\n');
    if (nl == std::string::npos) return false;
    std::string line = partial_.substr(0, nl);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    partial_.erase(0, nl + 1);
    lines.push_back(std::move(line));
    return true;
  }

  int fd_;
  std::ostream* out_;
  std::string partial_;
  bool eof_ = false;
};

class EditLineReader;
EditLineReader* g_reader = nullptr;  // libedit's callbacks are plain functions

class EditLineReader final : public LineReader {
 public:
  explicit EditLineReader(const LineReaderOptions& o) : options_(o) {
    in_ = fdopen(dup(o.fd), "r");
    g_reader = this;
    rl_readline_name = "exodyad";
    rl_catch_signals = 0;  // the REPL's own SIGINT handler decides what Ctrl-C does
    rl_instream = in_;
    rl_outstream = stdout;
    rl_initialize();
    // In its editing mode libedit reads ^C as a key (the terminal's ISIG is off): make it the
    // signal it is everywhere else, for the REPL's handler.
    rl_add_defun("exodyad-interrupt", &EditLineReader::on_ctrl_c, 3);
    rl_attempted_completion_function = &EditLineReader::complete;
    // '.' is part of a key ("hip.K"), so it does not break words.
    rl_basic_word_break_characters = " \t\n\"'`@$><=;|&{(,)}[]+-*/%^~#";
    using_history();
    stifle_history(static_cast<int>(o.history_size));
    if (!o.history_file.empty()) (void)read_history(o.history_file.c_str());
  }
  ~EditLineReader() override {
    rl_callback_handler_remove();  // the terminal back to its normal mode
    if (!options_.history_file.empty()) (void)write_history(options_.history_file.c_str());
    g_reader = nullptr;
    if (in_) std::fclose(in_);
  }

  void start_line(const std::string& prompt) override {
    prompt_ = prompt;
    // (Re)installing is what makes libedit show the prompt and read unbuffered again.
    rl_callback_handler_install(prompt_.c_str(), &EditLineReader::on_line);
    installed_ = true;
  }
  bool poll(double timeout, std::vector<std::string>& lines) override {
    if (eof_) return false;
    if (!installed_) return true;
    int ms = timeout_ms(timeout);
    const int fd = fileno(in_);
    // One character per rl_callback_read_char; stop at the end of a line (the caller prompts).
    while (installed_ && wait_readable(fd, ms)) {
      ms = 0;
      rl_callback_read_char();
    }
    for (std::string& l : done_) lines.push_back(std::move(l));
    done_.clear();
    return !eof_ || !lines.empty();
  }
  void discard_line() override {
    rl_replace_line("", 0);
    rl_callback_handler_remove();
    installed_ = false;
    std::fputs("\n", stdout);
    std::fflush(stdout);
  }
  void remember(const std::string& entry) override {
    if (!entry.empty()) add_history(entry.c_str());
  }
  bool terminal() const override { return true; }

 private:
  static void on_line(char* line) {
    EditLineReader* r = g_reader;
    if (!r) return;
    r->installed_ = false;  // libedit is back to buffered reading until start_line()
    if (line == nullptr) {
      r->eof_ = true;
      return;
    }
    r->done_.emplace_back(line);
    std::free(line);
  }

  static int on_ctrl_c(int, int) {
    (void)raise(SIGINT);
    return 0;
  }

  static char* next_match(const char* text, int state) {
    static std::vector<std::string> matches;
    static std::size_t next = 0;
    if (state == 0) {
      matches.clear();
      next = 0;
      if (g_reader && g_reader->options_.completions) {
        const std::size_t n = std::strlen(text);
        for (std::string& c : g_reader->options_.completions())
          if (c.compare(0, n, text) == 0) matches.push_back(std::move(c));
        std::sort(matches.begin(), matches.end());
        matches.erase(std::unique(matches.begin(), matches.end()), matches.end());
      }
    }
    return next < matches.size() ? strdup(matches[next++].c_str()) : nullptr;
  }
  static char** complete(const char* text, int /*start*/, int /*end*/) {
    rl_attempted_completion_over = 1;  // no file names
    return rl_completion_matches(text, &EditLineReader::next_match);
  }

  LineReaderOptions options_;
  FILE* in_ = nullptr;
  std::string prompt_;
  bool installed_ = false, eof_ = false;
  std::vector<std::string> done_;
};

}  // namespace

std::unique_ptr<LineReader> make_line_reader(const LineReaderOptions& options) {
  if (isatty(options.fd) == 1 && g_reader == nullptr)
    return std::make_unique<EditLineReader>(options);
  return std::make_unique<PlainLineReader>(options);
}

std::string default_history_file() {
  if (const char* h = std::getenv("EXODYAD_HISTORY")) return h;
  if (const char* home = std::getenv("HOME"); home && *home)
    return std::string(home) + "/.exodyad_history";
  return "";
}

}  // namespace exodyad::script
