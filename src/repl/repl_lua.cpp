#include "repl/repl_lua.hpp"

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <set>

#include "host/engine_host.hpp"
#include "script/coupling_spec.hpp"
#include "script/errors.hpp"
#include "script/lua_api.hpp"
#include "script/suggest.hpp"

namespace exodyad::script {
namespace {

Repl& repl_of(lua_State* L) { return owner_of<Repl>(L); }

void no_arguments(lua_State* L, const char* call) {
  if (lua_gettop(L) != 0) throw ScriptError(where(L, 1), std::string(call) + " takes no arguments");
}

int set_body(lua_State* L) {
  const std::string at = where(L, 1);
  if (lua_gettop(L) != 2 || lua_type(L, 1) != LUA_TSTRING)
    throw ScriptError(at, "set(key, value) takes a key and a value, e.g. set(\"hip.K\", 40)");
  const std::string key = lua_tostring(L, 1);
  if (lua_type(L, 2) == LUA_TNUMBER) {
    repl_of(L).set_value(key, lua_tonumber(L, 2), nullptr);
  } else if (lua_type(L, 2) == LUA_TSTRING) {
    const std::string word = lua_tostring(L, 2);
    repl_of(L).set_value(key, 0, &word);
  } else {
    throw ScriptError(at, "set(\"" + key +
                              "\", value): the value is a number or a direction, got " +
                              describe_value(L, 2));
  }
  return 0;
}
int coupling_body(lua_State* L) {
  no_arguments(L, "coupling()");
  const std::string s = repl_of(L).coupling_summary();
  lua_pushlstring(L, s.data(), s.size());
  return 1;
}
int off_body(lua_State* L) {
  no_arguments(L, "off()");
  repl_of(L).off();
  return 0;
}
int help_body(lua_State* L) {
  no_arguments(L, "help()");
  repl_of(L).show_help();
  return 0;
}
int keys_body(lua_State* L) {
  no_arguments(L, "keys()");
  repl_of(L).show_keys();
  return 0;
}
int quit_body(lua_State* L) {
  no_arguments(L, "quit()");
  repl_of(L).request_quit();
  return 0;
}

// Raw keys of the table at idx that are strings.
void string_keys(lua_State* L, int idx, std::vector<std::string>& out) {
  idx = lua_absindex(L, idx);
  lua_pushnil(L);
  while (lua_next(L, idx) != 0) {
    if (lua_type(L, -2) == LUA_TSTRING) out.emplace_back(lua_tostring(L, -2));
    lua_pop(L, 1);
  }
}

// __index of the REPL's environment (upvalues: the REPL's functions, the sandbox's globals).
int env_index(lua_State* L) {
  lua_pushvalue(L, 2);
  if (lua_rawget(L, lua_upvalueindex(1)) != LUA_TNIL) return 1;
  lua_pop(L, 1);
  lua_pushvalue(L, 2);
  if (lua_rawget(L, lua_upvalueindex(2)) != LUA_TNIL) return 1;
  lua_pop(L, 1);
  const std::string name =
      lua_type(L, 2) == LUA_TSTRING ? lua_tostring(L, 2) : describe_value(L, 2);
  std::vector<std::string> names;
  string_keys(L, 1, names);
  string_keys(L, lua_upvalueindex(1), names);
  string_keys(L, lua_upvalueindex(2), names);
  std::string msg = "undefined name '" + name + "'";
  if (auto hint = closest(name, names)) msg += "; did you mean '" + *hint + "'?";
  throw ScriptError(where(L, 1), msg + " ('help' lists the commands)");
}

// __newindex: the REPL's own variables; the functions and the protocol globals stay read-only.
int env_newindex(lua_State* L) {
  for (int up = 1; up <= 2; ++up) {
    lua_pushvalue(L, 2);
    if (lua_rawget(L, lua_upvalueindex(up)) != LUA_TNIL) {
      const std::string name =
          lua_type(L, 2) == LUA_TSTRING ? lua_tostring(L, 2) : describe_value(L, 2);
      throw ScriptError(where(L, 1), "cannot assign to '" + name + "': it is a " +
                                         (up == 1 ? "REPL" : "protocol") +
                                         " function or library (use another name)");
    }
    lua_pop(L, 1);
  }
  lua_settop(L, 3);
  lua_rawset(L, 1);
  return 0;
}

// ---- printing values -------------------------------------------------------------------------

std::string number_text(lua_State* L, int idx) {
  char buf[64];
  if (lua_isinteger(L, idx))
    std::snprintf(buf, sizeof buf, "%" PRId64, static_cast<std::int64_t>(lua_tointeger(L, idx)));
  else
    std::snprintf(buf, sizeof buf, "%.14g", static_cast<double>(lua_tonumber(L, idx)));
  return buf;
}

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out + "\"";
}

bool identifier(const std::string& s) {
  if (s.empty() || std::isdigit(static_cast<unsigned char>(s[0]))) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
  });
}

std::string value_text(lua_State* L, int idx, bool top, int indent, std::set<const void*>& seen);

std::string table_text(lua_State* L, int idx, int indent, std::set<const void*>& seen) {
  const void* p = lua_topointer(L, idx);
  if (seen.count(p) || indent > 8) return "{...}";
  if (!lua_checkstack(L, 4)) return "{...}";
  seen.insert(p);
  struct Entry {
    bool numeric;
    double n;
    std::string key, value;
  };
  std::vector<Entry> entries;
  lua_pushnil(L);
  while (lua_next(L, idx) != 0) {
    Entry e{lua_type(L, -2) == LUA_TNUMBER, 0, "", ""};
    if (e.numeric) {
      e.n = lua_tonumber(L, -2);
      e.key = "[" + number_text(L, -2) + "]";
    } else if (lua_type(L, -2) == LUA_TSTRING) {
      const std::string k = lua_tostring(L, -2);
      e.key = identifier(k) ? k : "[" + quoted(k) + "]";
    } else {
      e.key = "[" + std::string(luaL_typename(L, -2)) + "]";
    }
    e.value = value_text(L, lua_gettop(L), false, indent + 2, seen);
    entries.push_back(std::move(e));
    lua_pop(L, 1);
  }
  seen.erase(p);
  std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
    if (a.numeric != b.numeric) return a.numeric;
    return a.numeric ? a.n < b.n : a.key < b.key;
  });
  bool array = true;
  for (std::size_t i = 0; i < entries.size(); ++i)
    array = array && entries[i].numeric && entries[i].n == static_cast<double>(i + 1);
  std::string inline_text = "{";
  bool multiline = false;
  for (const Entry& e : entries) {
    inline_text += (inline_text.size() > 1 ? ", " : " ") + (array ? "" : e.key + " = ") + e.value;
    multiline = multiline || e.value.find('\n') != std::string::npos;
  }
  inline_text += entries.empty() ? "}" : " }";
  if (!multiline && inline_text.size() + static_cast<std::size_t>(indent) <= 90) return inline_text;
  const std::string pad(static_cast<std::size_t>(indent) + 2, ' ');
  std::string out = "{\n";
  for (const Entry& e : entries) out += pad + (array ? "" : e.key + " = ") + e.value + ",\n";
  return out + std::string(static_cast<std::size_t>(indent), ' ') + "}";
}

// An empty table that reads through a table __index (a library: its read-only proxy, sandbox.cpp)
// shows what it reads: the index of that table, pushed; else idx itself.
int read_through(lua_State* L, int idx) {
  idx = lua_absindex(L, idx);
  if (!lua_checkstack(L, 3)) return idx;
  lua_pushnil(L);
  if (lua_next(L, idx) != 0) {
    lua_pop(L, 2);
    return idx;
  }
  if (!lua_getmetatable(L, idx)) return idx;
  lua_pushliteral(L, "__index");
  lua_rawget(L, -2);
  lua_remove(L, -2);
  if (lua_type(L, -1) == LUA_TTABLE) return lua_gettop(L);
  lua_pop(L, 1);
  return idx;
}

std::string value_text(lua_State* L, int idx, bool top, int indent, std::set<const void*>& seen) {
  char buf[64];
  switch (lua_type(L, idx)) {
    case LUA_TNIL:
      return "nil";
    case LUA_TBOOLEAN:
      return lua_toboolean(L, idx) ? "true" : "false";
    case LUA_TNUMBER:
      return number_text(L, idx);
    case LUA_TSTRING: {
      std::size_t n = 0;
      const char* s = lua_tolstring(L, idx, &n);
      return top ? std::string(s, n) : quoted(std::string(s, n));
    }
    case LUA_TTABLE: {
      const int top = lua_gettop(L);
      std::string text = table_text(L, read_through(L, idx), indent, seen);
      lua_settop(L, top);
      return text;
    }
    case LUA_TUSERDATA:
      if (const CouplingSpec* spec = to_coupling(L, idx)) return "coupling: " + summarize(*spec);
      [[fallthrough]];
    default:
      std::snprintf(buf, sizeof buf, "%s: %p", luaL_typename(L, idx), lua_topointer(L, idx));
      return buf;
  }
}

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// The REPL's commands run on a thread of their own with this count hook instead of the
// sandbox's: Ctrl-C (the REPL's flag, also in `exodyad run --repl`, whose sandbox polls only the
// run's cancellation) and a runaway budget, both sticky within the command so that a pcall in
// it cannot swallow them.
constexpr int kHookEvery = 1000;
constexpr std::uint64_t kCommandBudget = 10'000'000;  // Lua instructions, as the sandbox's
struct CommandHook {
  std::uint64_t instructions = 0;
  const char* why = nullptr;
} g_command;

void command_hook(lua_State* L, lua_Debug* /*ar*/) {
  if (g_command.why == nullptr) {
    g_command.instructions += kHookEvery;
    if (ReplSignals::interrupt_pending())
      g_command.why = "interrupted (Ctrl-C)";
    else if (g_command.instructions > kCommandBudget)
      g_command.why =
          "runaway command: more than 10000000 Lua instructions (an endless loop?); stopped";
    else
      return;
    lua_sethook(L, &command_hook, LUA_MASKCOUNT, 1);  // from now on at every instruction
  }
  luaL_error(L, "%s", g_command.why);
}

}  // namespace

lua_State* Repl::Lua::command_thread() {
  lua_State* L = sandbox->state();
  if (thread_ref == LUA_NOREF) {
    lua_newthread(L);
    thread_ref = luaL_ref(L, LUA_REGISTRYINDEX);
  }
  lua_rawgeti(L, LUA_REGISTRYINDEX, thread_ref);
  lua_State* co = lua_tothread(L, -1);
  lua_pop(L, 1);
  return co;
}

void Repl::Lua::arm_command_hook(lua_State* thread) {
  g_command = CommandHook{};
  lua_sethook(thread, &command_hook, LUA_MASKCOUNT, kHookEvery);
}

std::string format_values(lua_State* L, int first) {
  std::string out;
  std::set<const void*> seen;
  for (int i = first; i <= lua_gettop(L); ++i) {
    if (i > first) out += "\t";
    out += value_text(L, i, true, 0, seen);
  }
  return out;
}

Repl::Lua::Lua(Repl& r, EngineHost& host) : repl(r) {
  SandboxOptions so;
  so.print = [&r](std::string_view text) { r.out() << text << "\n" << std::flush; };
  so.interrupted = [] { return ReplSignals::interrupt_pending(); };
  run_options.sandbox = so;
  run_options.prompts = PromptMode::AssumeYes;
  timeline.hardware = host.hardware_limits();
  timeline.limits = timeline.hardware;
  timeline.protocol.name = "repl";
  own_sandbox = std::make_unique<Sandbox>(".", so);
  sandbox = own_sandbox.get();
  own_session = std::make_unique<ProtocolSession>(*sandbox, host, run_options, timeline);
  own_session->hardware = timeline.hardware;
  own_session->effective = timeline.limits;
  // The host is started by the REPL itself: the protocol API must not begin a protocol (its
  // limits cannot change while the loop thread runs).
  own_session->started = true;
  own_session->declared = true;
  set_owner(sandbox->state(), own_session.get());
  define_protocol_api(*sandbox);
  define_environment();
}

Repl::Lua::Lua(Repl& r, Sandbox& protocol_sandbox) : repl(r), sandbox(&protocol_sandbox) {
  define_environment();
}

void Repl::Lua::define_environment() {
  lua_State* L = sandbox->state();
  set_owner(L, &repl);
  lua_newtable(L);  // the environment
  lua_newtable(L);  // its metatable
  lua_newtable(L);  // the REPL's functions
  const luaL_Reg functions[] = {{"set", &guarded<set_body>},
                                {"coupling", &guarded<coupling_body>},
                                {"off", &guarded<off_body>},
                                {"help", &guarded<help_body>},
                                {"keys", &guarded<keys_body>},
                                {"quit", &guarded<quit_body>},
                                {nullptr, nullptr}};
  luaL_setfuncs(L, functions, 0);
  sandbox->push_globals(L);
  lua_pushvalue(L, -2);
  lua_pushvalue(L, -2);
  lua_pushcclosure(L, &guarded<env_index>, 2);
  lua_setfield(L, -4, "__index");
  lua_pushcclosure(L, &guarded<env_newindex>, 2);
  lua_setfield(L, -2, "__newindex");
  lua_setmetatable(L, -2);
  env_ref = luaL_ref(L, LUA_REGISTRYINDEX);
}

Repl::Lua::~Lua() = default;

std::vector<std::string> Repl::Lua::names() const {
  lua_State* L = sandbox->state();
  std::vector<std::string> out = sandbox->global_names();
  lua_rawgeti(L, LUA_REGISTRYINDEX, env_ref);
  string_keys(L, -1, out);
  if (lua_getmetatable(L, -1)) {
    lua_getfield(L, -1, "__index");
    if (lua_getupvalue(L, -1, 1)) {
      string_keys(L, -1, out);
      lua_pop(L, 1);
    }
    lua_pop(L, 2);
  }
  lua_pop(L, 1);
  return out;
}

Repl::Lua::Outcome Repl::Lua::evaluate(const std::string& chunk) {
  lua_State* L = command_thread();
  const int base = lua_gettop(L);
  lua_pushcfunction(L, &located_message_handler);
  const std::string as_expression = "return " + chunk;
  if (luaL_loadbufferx(L, as_expression.data(), as_expression.size(), "=repl", "t") != LUA_OK) {
    lua_pop(L, 1);
    if (luaL_loadbufferx(L, chunk.data(), chunk.size(), "=repl", "t") != LUA_OK) {
      const std::string msg = lua_tostring(L, -1) ? lua_tostring(L, -1) : "syntax error";
      lua_settop(L, base);
      if (ends_with(msg, "<eof>")) return Outcome::kIncomplete;
      repl.out() << msg << "\n";
      return Outcome::kDone;
    }
  }
  lua_rawgeti(L, LUA_REGISTRYINDEX, env_ref);
  lua_setupvalue(L, -2, 1);
  arm_command_hook(L);
  if (lua_pcall(L, 0, LUA_MULTRET, base + 1) != LUA_OK) {
    const std::string msg = error_message(L, -1);
    repl.out() << msg << "\n";
  } else if (lua_gettop(L) > base + 1) {
    repl.out() << format_values(L, base + 2) << "\n";
  }
  lua_settop(L, base);
  if (sandbox->stopped()) {  // the sandbox stopped a protocol function: the next command runs
    sandbox->clear_stop();
    sandbox->install_hook(L);
  }
  repl.out() << std::flush;
  return Outcome::kDone;
}

}  // namespace exodyad::script
