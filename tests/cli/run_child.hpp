#pragma once
// The built exodyad binary as a child process of a test: stdin /dev/null, stdout and stderr into
// files of a test folder (or stdout into a pipe that the test reads, as `| head -1` would).
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "script/script_test_support.hpp"

extern char** environ;

namespace exodyad::script::test {

inline std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

inline const std::string kExodyad = std::string(EXODYAD_BINARY_DIR) + "/src/cli/exodyad";

class Child {
 public:
  enum class Stdout { kFile, kPipe };
  // In the working directory `cwd` (empty: the test's).
  Child(const TempDir& dir, std::vector<std::string> args, const std::filesystem::path& cwd)
      : Child(dir, std::move(args), Stdout::kFile, cwd) {}
  Child(const TempDir& dir, std::vector<std::string> args, Stdout out = Stdout::kFile,
        const std::filesystem::path& cwd = {})
      : out_(dir.path() / "stdout"), err_(dir.path() / "stderr") {
    args.insert(args.begin(), kExodyad);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    int pipe_fds[2] = {-1, -1};
    if (out == Stdout::kPipe) {
      EXPECT_EQ(::pipe2(pipe_fds, O_CLOEXEC), 0);
    }
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    if (!cwd.empty()) posix_spawn_file_actions_addchdir_np(&fa, cwd.c_str());
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    if (out == Stdout::kPipe)
      posix_spawn_file_actions_adddup2(&fa, pipe_fds[1], 1);
    else
      posix_spawn_file_actions_addopen(&fa, 1, out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&fa, 2, err_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    EXPECT_EQ(posix_spawn(&pid_, kExodyad.c_str(), &fa, nullptr, argv.data(), environ), 0);
    posix_spawn_file_actions_destroy(&fa);
    if (out == Stdout::kPipe) {
      ::close(pipe_fds[1]);
      pipe_ = pipe_fds[0];
    }
  }
  ~Child() {
    if (pipe_ >= 0) ::close(pipe_);
    if (pid_ > 0 && status_ < 0) {
      ::kill(pid_, SIGKILL);
      wait();
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  // Exit status, or 128 + the signal that ended it.
  int wait() {
    int raw = 0;
    if (status_ < 0 && ::waitpid(pid_, &raw, 0) == pid_)
      status_ = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
    return status_;
  }
  void signal(int sig) const { ::kill(pid_, sig); }
  // wait(), but a child that has not ended after `limit` is killed (a run hanging on its input
  // must fail the test, not hang it): its status is then 128 + SIGKILL.
  int wait_at_most(std::chrono::seconds limit) {
    const auto until = std::chrono::steady_clock::now() + limit;
    int raw = 0;
    while (status_ < 0 && ::waitpid(pid_, &raw, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() > until) ::kill(pid_, SIGKILL);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (status_ < 0) status_ = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
    return status_;
  }
  // True once the child has exited (reaped; wait() then returns its status at once).
  bool exited() {
    int raw = 0;
    if (status_ < 0 && ::waitpid(pid_, &raw, WNOHANG) == pid_)
      status_ = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
    return status_ >= 0;
  }
  pid_t pid() const { return pid_; }
  std::string out() const { return slurp(out_); }
  std::string err() const { return slurp(err_); }

  // Stdout::kPipe: what `| head -1` does: reads up to the first line's end, then closes the pipe.
  std::string read_first_line_and_close() {
    std::string text;
    char c = 0;
    while (text.find('\n') == std::string::npos && ::read(pipe_, &c, 1) == 1) text += c;
    ::close(pipe_);
    pipe_ = -1;
    return text;
  }

 private:
  std::filesystem::path out_, err_;
  pid_t pid_ = -1;
  int status_ = -1;
  int pipe_ = -1;
};

// A hardware description of the simulated dyad for real-time runs on a loaded 2-core machine,
// which overruns now and then (not the fault under test).
inline std::filesystem::path tolerant_sim_dyad(const TempDir& dir) {
  return dir.write("hw.lua",
                   "return { supervisor = { max_overruns = 31, overrun_window = 0.1 } }\n");
}

// Waits (60 s at most) until the first trial of a run has begun: its start reaches events.csv
// within the writer's 1 s flush.
inline bool wait_for_trial_start(const std::filesystem::path& session) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (slurp(session / "events.csv").find(",trial_start,") == std::string::npos) {
    if (std::chrono::steady_clock::now() >= until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return true;
}

}  // namespace exodyad::script::test
