#pragma once
// Internal to the REPL (repl.cpp, repl_lua.cpp): its Lua side. A sandbox with the protocol API
// over the host (state(), now(), mark(), joint{}, ...), the REPL's functions, and its own
// environment table in front of the read-only globals.
#include <memory>
#include <string>
#include <vector>

#include "repl/repl.hpp"
#include "script/protocol_runner.hpp"
#include "script/protocol_session.hpp"
#include "script/sandbox.hpp"

namespace exodyad::script {

struct Repl::Lua {
  // Its own sandbox and the protocol API over `host` (exodyad repl).
  Lua(Repl& repl, EngineHost& host);
  // On a running protocol's sandbox (exodyad run --repl): only the environment is added.
  Lua(Repl& repl, Sandbox& protocol_sandbox);
  ~Lua();

  enum class Outcome : std::uint8_t { kDone, kIncomplete };
  // Compiles and runs one chunk in the REPL's environment: as an expression first (its values
  // printed), else as statements. kIncomplete: the chunk ends before its syntax does ('<eof>').
  Outcome evaluate(const std::string& chunk);
  // Every name the environment resolves (for completion and the did-you-mean).
  std::vector<std::string> names() const;

  void define_environment();
  lua_State* command_thread();  // the thread REPL commands run on (created once)
  static void arm_command_hook(lua_State* thread);

  Repl& repl;
  RunOptions run_options;
  Timeline timeline;
  std::unique_ptr<Sandbox> own_sandbox;  // exodyad repl only
  std::unique_ptr<ProtocolSession> own_session;
  Sandbox* sandbox = nullptr;
  int env_ref = -2;     // LUA_NOREF
  int thread_ref = -2;  // LUA_NOREF
};

// The values at [first, top] as the REPL prints them (tables expanded, strings plain at the top
// level), tab-separated. Uses no Lua call that can raise.
std::string format_values(lua_State* L, int first);

}  // namespace exodyad::script
