#pragma once
// One Lua 5.4 state for protocols and hardware descriptions, sandboxed:
// - a whitelisted environment: basic functions (no dofile, loadfile, rawset; load for text chunks
//   only; collectgarbage for "count", "collect", "step" and "isrunning" only), string (no dump),
//   table, math (random seeded with a fixed seed, randomseed only with an explicit seed), utf8,
//   coroutine; no io, os, debug, package or require;
// - include("relative/path.lua") instead of require, confined to the folder of the first file
//   (real paths are compared, so neither ".." nor a symlink leaves it);
// - strict, read-only globals: reading or writing an undefined global is an error naming
//   file:line and the name, with a "did you mean" among the defined globals;
// - an instruction budget (count hook) that stops a runaway script; the count is reset whenever
//   the script hands control back (reset_budget()), and the stop is sticky (a pcall in the
//   script cannot swallow it);
// - a memory limit (allocator), and deterministic: no clock, no time-seeded random numbers.
//
// Everything runs on the thread that owns the Sandbox (the script thread).
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

struct lua_State;
struct lua_Debug;
typedef int (*lua_CFunction)(lua_State*);

namespace exodyad::script {

struct SandboxOptions {
  std::uint64_t instruction_budget = 10'000'000;  // Lua VM instructions between hand-backs
  std::size_t memory_limit = 64u << 20;           // bytes
  // Where print() goes (one call per print, without the newline); default: stdout.
  std::function<void(std::string_view)> print;
  // Polled by the count hook: true stops the script with "interrupted" (Ctrl-C).
  std::function<bool()> interrupted;
  // Called for every file include() loads, with its display name and the text that was loaded
  // (what the session records of a protocol's parts).
  std::function<void(const std::string& file, const std::string& text)> included;
};

class Sandbox {
 public:
  // root: the folder include() is confined to (the folder of the protocol or hardware file).
  explicit Sandbox(const std::filesystem::path& root, SandboxOptions options = {});
  ~Sandbox();
  Sandbox(const Sandbox&) = delete;
  Sandbox& operator=(const Sandbox&) = delete;

  lua_State* state() const { return L_; }
  static Sandbox& of(lua_State* L);  // the Sandbox owning L (any of its threads)

  // Defines a read-only global of the environment (an API function or value on the stack top).
  void define(const char* name, lua_CFunction fn);
  void define_top(const char* name);  // pops the value on the stack top
  std::vector<std::string> global_names() const;
  // Pushes the table of the defined globals (raw, no strict metatable) on `thread`'s stack: the
  // REPL's environment reads them through its own table.
  void push_globals(lua_State* thread) const;

  // Loads a text chunk from `file` and pushes it as a function whose _ENV is the sandbox
  // environment. Throws ScriptError("file:line", reason) on a syntax error or text that is not
  // UTF-8, ScriptError("file", ...) if it cannot be read as an input file (read_input_file();
  // `what` names it there). The chunk is named by display_name(file). Pushes on `thread` (a
  // thread of this state; default the main one). Returns the text it loaded.
  std::string load_file(const std::filesystem::path& file, lua_State* thread = nullptr,
                        std::string_view what = "Lua file");
  // How files are named in messages: relative to the working directory when inside it.
  static std::string display_name(const std::filesystem::path& file);
  // Resolves include()'s argument against the directory of the including chunk (by its chunk
  // name) and checks it stays inside the root. Throws ScriptError(where, reason).
  std::filesystem::path resolve_include(const std::string& relative, const std::string& chunk,
                                        const std::string& where) const;

  // The budget starts again (call whenever the script hands control back to C++).
  void reset_budget();
  // Installs the count hook on a thread of this state (new threads inherit it).
  void install_hook(lua_State* thread) const;
  bool stopped() const { return !stop_reason_.empty(); }
  const std::string& stop_reason() const { return stop_reason_; }  // "file:line: runaway ..."
  // The REPL after an interrupted or runaway command: the stop is forgotten and the budget
  // starts again; install_hook() again on the thread that was stopped.
  void clear_stop();

  const SandboxOptions& options() const { return options_; }
  // Set by the scheduler before resuming: the call that yielded raises it (file:line: reason).
  std::string pending_error;

 private:
  static void* allocate(void* ud, void* ptr, std::size_t osize, std::size_t nsize);
  static void count_hook(lua_State* L, ::lua_Debug* ar);
  void open_libraries();

  SandboxOptions options_;
  std::filesystem::path root_;  // canonical
  std::size_t used_ = 0;
  std::uint64_t instructions_ = 0;
  std::string stop_reason_;
  std::map<std::string, std::filesystem::path> chunk_dirs_;  // chunk name -> canonical folder
  lua_State* L_ = nullptr;
  int env_ref_ = 0;      // the environment proxy (empty table, strict metatable)
  int globals_ref_ = 0;  // the defined globals behind it
};

}  // namespace exodyad::script
