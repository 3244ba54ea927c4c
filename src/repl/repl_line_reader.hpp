#pragma once
// How the REPL reads its input without blocking the script thread: the thread polls
// the input for at most a given time, between its other work (in `exodyad run --repl`, the
// protocol's waits), and gets complete lines. On a terminal, libedit's callback interface
// (rl_callback_handler_install / rl_callback_read_char, fed one character at a time when poll()
// says there is input) gives line editing, history in a file and tab completion; otherwise
// (a pipe, a file) lines are read as they come, with the prompt printed.
//
// libedit keeps global state: at most one LineReader exists at a time.
#include <functional>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

namespace exodyad::script {

class LineReader {
 public:
  virtual ~LineReader() = default;
  // Shows the prompt; the next line typed belongs to it.
  virtual void start_line(const std::string& prompt) = 0;
  // Waits at most `timeout` s for input (less when a signal arrives) and appends the lines it
  // completed to `lines` (at most one per call on a terminal: the caller starts the next one).
  // False once the input ended (Ctrl-D on an empty line, end of file).
  virtual bool poll(double timeout, std::vector<std::string>& lines) = 0;
  // Ctrl-C at the prompt: the line being typed is dropped (the caller starts a new one).
  virtual void discard_line() = 0;
  // An entry for the history (saved to the history file when the reader ends).
  virtual void remember(const std::string& entry) = 0;
  virtual bool terminal() const = 0;
};

struct LineReaderOptions {
  int fd = 0;                   // the input (the terminal, or a pipe)
  std::ostream* out = nullptr;  // prompts of the plain reader; nullptr: std::cout
  std::string history_file;     // "" = no history file
  std::size_t history_size = 1000;
  // Candidates for tab completion (called on the script thread, while it polls).
  std::function<std::vector<std::string>()> completions;
};

// libedit when `fd` is a terminal, the plain reader otherwise.
std::unique_ptr<LineReader> make_line_reader(const LineReaderOptions& options);

// $EXODYAD_HISTORY if set (empty: no history file), else $HOME/.exodyad_history ("" without HOME).
std::string default_history_file();

}  // namespace exodyad::script
