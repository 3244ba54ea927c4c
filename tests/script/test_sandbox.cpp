// The sandbox: what a protocol may and may not reach, strict globals, include confinement, the
// instruction budget, the memory limit, determinism; the owners API functions find.
#include <gtest/gtest.h>

#include <filesystem>

#include "script/lua_api.hpp"
#include "script/protocol_runner.hpp"
#include "script/sandbox.hpp"
#include "script/virtual_host.hpp"
#include "script_test_support.hpp"

namespace exodyad::script {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

struct Outcome {
  RunResult result;
  std::vector<std::string> printed;
};

Outcome run_text(const TempDir& dir, const std::string& text, const std::string& name = "p.lua") {
  const fs::path file = dir.write(name, text);
  VirtualHost host;
  Outcome out;
  RunOptions options;
  options.prompts = PromptMode::AssumeYes;
  options.sandbox.print = [&out](std::string_view s) { out.printed.emplace_back(s); };
  out.result = run_protocol(file, host, options);
  return out;
}

std::string error_of(const std::string& text) {
  TempDir dir;
  const Outcome o = run_text(dir, text);
  EXPECT_EQ(o.result.status, RunStatus::Error) << text;
  const std::string prefix = (dir.path() / "p.lua").string() + ":";
  const std::string& e = o.result.error;
  return e.rfind(prefix, 0) == 0 ? e.substr(prefix.size()) : "(elsewhere) " + e;
}

TEST(Sandbox, WhitelistedLibrariesWork) {
  TempDir dir;
  const Outcome o = run_text(dir,
                             "print(string.format('%.1f', math.pi), table.concat({1, 2}, '+'),\n"
                             "      utf8.char(72, 105), select('#', 1, 2, 3))\n"
                             "local co = coroutine.wrap(function() coroutine.yield(7) end)\n"
                             "print(co(), type(pcall), tostring(nil), tonumber('12'))\n"
                             "print(load('return 1 + 1')())\n");
  ASSERT_EQ(o.result.status, RunStatus::Completed) << o.result.error;
  ASSERT_EQ(o.printed.size(), 3u);
  EXPECT_EQ(o.printed[0], "3.1\t1+2\tHi\t3");
  EXPECT_EQ(o.printed[1], "7\tfunction\tnil\t12");
  EXPECT_EQ(o.printed[2], "2");
}

// The libraries are shared by everything in the state (a protocol and the REPL beside it): no
// chunk changes them, through the global or through the strings' metatable; reading is as before.
TEST(Sandbox, LibrariesAreReadOnly) {
  EXPECT_EQ(error_of("string.format = nil"),
            "1: cannot assign to 'string.format': the libraries are read-only (keep your own in a "
            "local: local fmt = string.format)");
  EXPECT_EQ(error_of("\nmath.pi = 3").substr(0, 32), "2: cannot assign to 'math.pi': t");
  for (const char* write : {"table.insert = print", "utf8.char = nil", "coroutine.wrap = nil",
                            "string.myfield = 1", "math[1] = 2"})
    EXPECT_NE(error_of(write).find("the libraries are read-only"), std::string::npos) << write;
  EXPECT_NE(error_of("getmetatable('').__index.format = nil").find("attempt to index a nil value"),
            std::string::npos);
  EXPECT_NE(error_of("setmetatable(string, {})").find("cannot change a protected metatable"),
            std::string::npos);
  TempDir dir;
  const Outcome o =
      run_text(dir,
               "local n = 0\n"
               "for k, v in pairs(string) do if k == 'format' then n = n + 1 end end\n"
               "print(getmetatable('x'), getmetatable(math), n)\n"
               "print(('%d'):format(4), ('ab'):upper(), #('abc'):rep(2), math.pi > 3)\n");
  ASSERT_EQ(o.result.status, RunStatus::Completed) << o.result.error;
  ASSERT_EQ(o.printed.size(), 2u);
  EXPECT_EQ(o.printed[0], "the string metatable is locked\tthe libraries are read-only\t1");
  EXPECT_EQ(o.printed[1], "4\tAB\t6\ttrue");
}

TEST(Sandbox, ForbiddenNamesSayWhy) {
  EXPECT_EQ(error_of("\nio.write('x')"),
            "2: protocols cannot read or write files (use print() and mark())");
  EXPECT_EQ(error_of("os.exit(1)"),
            "1: no os library in protocols (use now() for the engine's clock; os.execute and "
            "os.exit are forbidden)");
  EXPECT_EQ(error_of("debug.traceback()"), "1: the debug library is not available in protocols");
  EXPECT_EQ(error_of("package.path = ''"),
            "1: no package library in protocols (use include(\"relative/path.lua\"))");
  EXPECT_EQ(error_of("dofile('x.lua')"),
            "1: dofile is not available in protocols: use include(\"relative/path.lua\")");
  EXPECT_EQ(error_of("loadfile('x.lua')"),
            "1: loadfile is not available in protocols: use include(\"relative/path.lua\")");
  EXPECT_EQ(error_of("rawset({}, 1, 1)"), "1: rawset is not available in protocols");
}

TEST(Sandbox, StringDumpIsGoneAndCollectgarbageIsRestricted) {
  TempDir dir;
  const Outcome o = run_text(dir, "print(string.dump, ('x').dump, collectgarbage('count') > 0)\n");
  ASSERT_EQ(o.result.status, RunStatus::Completed) << o.result.error;
  EXPECT_EQ(o.printed.at(0), "nil\tnil\ttrue");
  EXPECT_EQ(error_of("collectgarbage('stop')"),
            "1: collectgarbage(\"stop\") is not allowed in protocols (only \"collect\", \"count\", "
            "\"step\", \"isrunning\")");
}

TEST(Sandbox, LoadTakesTextChunksOnly) {
  EXPECT_EQ(error_of("local f = load(string.char(27) .. 'Lua')"),
            "1: load: binary chunks are not allowed in protocols");
  EXPECT_EQ(error_of("local f = load('return 1', 'x', 'b')"),
            "1: load: binary chunks are not allowed in protocols");
  EXPECT_EQ(error_of("local f = load('return 1', 'x', 't', {})"),
            "1: load: a loaded chunk always runs in the protocol's environment (no env argument)");
  EXPECT_EQ(error_of("local f = load(function() return nil end)"),
            "1: load: only a string with Lua source text can be loaded, got function");
  // A loaded chunk lives in the same strict environment.
  EXPECT_EQ(error_of("load('x = 1')()"),
            "(elsewhere) [string \"x = 1\"]:1: assignment to undefined global 'x': protocols "
            "declare their variables with local (local x = ...)");
}

TEST(Sandbox, StrictGlobalsNameTheLineAndSuggest) {
  EXPECT_EQ(error_of("local x = 1\n\nstifness = 80\n"),
            "3: assignment to undefined global 'stifness': protocols declare their variables "
            "with local (local stifness = ...)");
  EXPECT_EQ(error_of("local stiffness = 70\nstifness = 80\n"),
            "2: assignment to undefined global 'stifness' (did you mean the local 'stiffness'?): "
            "protocols declare their variables with local (local stifness = ...)");
  EXPECT_EQ(error_of("local stiffness = 70\nlocal k = stifness\n"),
            "2: undefined global 'stifness' (did you mean the local 'stiffness'?) (protocols read "
            "only their locals, the protocol functions and the libraries)");
  EXPECT_EQ(error_of("trail{ name = 'x', duration = 1 }"),
            "1: undefined global 'trail' (did you mean 'trial'?) (protocols read only their "
            "locals, the protocol functions and the libraries)");
  EXPECT_EQ(error_of("trial = nil"),
            "1: cannot assign to 'trial': it is a protocol function or library (use a local "
            "variable with another name)");
}

TEST(Sandbox, TheEnvironmentsMetatableIsLocked) {
  TempDir dir;
  const Outcome o =
      run_text(dir, "print(pcall(setmetatable, _ENV, {}))\nprint(getmetatable(_ENV))\n");
  ASSERT_EQ(o.result.status, RunStatus::Completed) << o.result.error;
  EXPECT_EQ(o.printed.at(0), "false\tcannot change a protected metatable");
  EXPECT_EQ(o.printed.at(1), "the protocol environment is locked");
}

TEST(Sandbox, RunawayLoopIsStoppedAndPcallCannotSwallowIt) {
  EXPECT_EQ(error_of("local n = 0\nwhile true do n = n + 1 end\n"),
            "2: runaway script: more than 10000000 Lua instructions without waiting for the "
            "engine (an endless loop?); stopped by the sandbox");
  // Each pcall'd inner loop is stopped; the outer loop must not keep the script alive.
  TempDir dir;
  const Outcome o =
      run_text(dir,
               "local caught = 0\nwhile true do\n  pcall(function() while true do end end)\n"
               "  caught = caught + 1\nend\n");
  EXPECT_EQ(o.result.status, RunStatus::Error);
  EXPECT_NE(o.result.error.find("runaway script"), std::string::npos) << o.result.error;
}

TEST(Sandbox, TheBudgetStartsAgainAtEveryWait) {
  // 8 waits of ~4 million instructions each: over the budget in total, never between two waits.
  TempDir dir;
  const Outcome o = run_text(dir,
                             "for i = 1, 8 do\n"
                             "  local n = 0\n"
                             "  for k = 1, 1000000 do n = n + k end\n"
                             "  rest(1)\n"
                             "end\n");
  EXPECT_EQ(o.result.status, RunStatus::Completed) << o.result.error;
}

TEST(Sandbox, MemoryIsLimited) {
  TempDir dir;
  const Outcome o = run_text(dir, "local s = string.rep('x', 200 * 1024 * 1024)\n");
  EXPECT_EQ(o.result.status, RunStatus::Error);
  EXPECT_NE(o.result.error.find("not enough memory (a protocol may use at most 64 MB)"),
            std::string::npos)
      << o.result.error;
}

TEST(Sandbox, RandomNumbersAreDeterministic) {
  TempDir a, b;
  const char* text = "print(math.random(1, 1000000), math.random())\n";
  const Outcome x = run_text(a, text), y = run_text(b, text);
  ASSERT_EQ(x.result.status, RunStatus::Completed) << x.result.error;
  EXPECT_EQ(x.printed, y.printed);
  EXPECT_EQ(error_of("math.randomseed()"),
            "1: math.randomseed needs an integer seed in protocols (runs are deterministic)");
}

TEST(Include, RunsFilesOfTheFolderRelativeToTheIncludingFile) {
  TempDir dir;
  dir.write("conditions/soft.lua",
            "local values = include('../values.lua')\n"
            "trial{ name = 'soft', duration = values.duration, coupling = joint{ K = 30 } }\n"
            "return 'soft done'\n");
  dir.write("values.lua", "return { duration = 12 }\n");
  const Outcome o = run_text(dir, "print(include('conditions/soft.lua'))\n", "main.lua");
  ASSERT_EQ(o.result.status, RunStatus::Completed) << o.result.error;
  EXPECT_EQ(o.printed.at(0), "soft done");
  ASSERT_EQ(o.result.timeline.trials.size(), 1u);
  EXPECT_DOUBLE_EQ(o.result.timeline.trials[0].duration, 12);
  // The trial's location is the included file's line.
  EXPECT_EQ(o.result.timeline.trials[0].where,
            (dir.path() / "conditions/soft.lua").string() + ":2");
}

TEST(Include, RefusesAbsolutePathsAndEveryWayOut) {
  TempDir outside;
  const fs::path secret = outside.write("secret.lua", "return 1\n");
  TempDir dir;
  dir.write("sub/p.lua",
            "include('../../" + outside.path().filename().string() + "/secret.lua')\n");
  fs::create_symlink(secret, dir.path() / "link.lua");
  EXPECT_EQ(error_of("include('/etc/hostname')"),
            "1: include(\"/etc/hostname\"): absolute paths are not allowed; give a path relative "
            "to the including file, inside the protocol's folder");
  {
    const Outcome o = run_text(dir, "include('link.lua')\n", "main.lua");
    EXPECT_EQ(o.result.error, (dir.path() / "main.lua").string() + ":1: include(\"link.lua\"): " +
                                  secret.string() + " is outside the protocol's folder " +
                                  dir.path().string() + " (include only files inside it)");
  }
  {
    const fs::path p = dir.path() / "sub/p.lua";
    VirtualHost host;
    const RunResult r = run_protocol(p, host);  // root: sub/, so ../.. leaves it
    EXPECT_NE(r.error.find(p.string() + ":1: include(\"../../"), std::string::npos) << r.error;
    EXPECT_NE(r.error.find("is outside the protocol's folder"), std::string::npos) << r.error;
  }
  EXPECT_EQ(error_of("include('missing.lua')").find("1: include(\"missing.lua\"): cannot open "),
            0u);
}

TEST(Include, ACycleIsStopped) {
  TempDir dir;
  dir.write("a.lua", "include('b.lua')\n");
  dir.write("b.lua", "include('a.lua')\n");
  const Outcome o = run_text(dir, "include('a.lua')\n", "main.lua");
  EXPECT_EQ(o.result.status, RunStatus::Error);
  EXPECT_NE(o.result.error.find("includes nested more than 16 deep"), std::string::npos)
      << o.result.error;
}

// The protocol session and the REPL share one state during `exodyad run --repl`: each is found
// by its own type from any thread of the state, and an API function without its owner is an
// error rather than a stray pointer.
TEST(Owners, EachOwnerIsFoundByItsTypeFromEveryThread) {
  struct Session {
    int id = 1;
  } session;
  struct Prompt {
    int id = 2;
  } prompt;
  Sandbox sandbox(".");
  lua_State* L = sandbox.state();
  EXPECT_THROW(owner_of<Session>(L), std::logic_error);
  set_owner(L, &session);
  EXPECT_THROW(owner_of<Prompt>(L), std::logic_error);
  set_owner(L, &prompt);
  lua_State* thread = lua_newthread(L);
  EXPECT_EQ(&owner_of<Session>(thread), &session);
  EXPECT_EQ(&owner_of<Prompt>(thread), &prompt);
  lua_pop(L, 1);
  set_owner<Session>(L, nullptr);
  EXPECT_THROW(owner_of<Session>(L), std::logic_error);
  EXPECT_EQ(owner_of<Prompt>(L).id, 2);
}

}  // namespace
}  // namespace exodyad::script
