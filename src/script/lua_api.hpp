#pragma once
// The Lua 5.4 C API (Debian's liblua5.4, built as C: errors and yields are longjmps). Every
// lua_CFunction of this layer goes through guarded() so that no C++ object with a destructor is
// alive in a frame a longjmp crosses.
extern "C" {
#include <lauxlib.h>
#include <lua.h>
#include <lualib.h>
}

#include <stdexcept>
#include <string>

static_assert(LUA_VERSION_NUM == 504, "exodyad's script layer is written for Lua 5.4");

namespace exodyad::script {

// What a guarded body may return besides a result count.
inline constexpr int kYieldToScheduler = -1;  // yield the protocol coroutine (see scheduler)
inline constexpr int kCallIncluded = -2;  // call the chunk on top of the stack, return its results

// Runs body(L) catching C++ exceptions; on an exception pushes its message and returns false.
bool call_guarded(lua_State* L, int (*body)(lua_State*), int& result);

// Continuation of a yield to the scheduler: returns the values the scheduler resumed with, or
// raises the error the scheduler left for the yielded call (e.g. a wait_cycles timeout).
int resume_continuation(lua_State* L, int status, lua_KContext ctx);
int include_continuation(lua_State* L, int status, lua_KContext ctx);

// A lua_CFunction around body: exceptions become Lua errors (message as thrown, so it carries its
// own "file:line: "), sentinel results become a yield or a yieldable call.
template <int (*Body)(lua_State*)>
int guarded(lua_State* L) {
  int result = 0;
  if (!call_guarded(L, Body, result)) return lua_error(L);
  if (result == kYieldToScheduler) return lua_yieldk(L, 0, 0, &resume_continuation);
  if (result == kCallIncluded) {
    const lua_KContext base = lua_gettop(L) - 1;
    lua_callk(L, 0, LUA_MULTRET, base, &include_continuation);
    return include_continuation(L, LUA_OK, base);
  }
  return result;
}

// The C++ object an API function works for (the protocol session, the REPL), one per type,
// found from any thread of the state under a registry key of its own: the address of
// kOwnerKey<Owner>. set_owner(L, nullptr) forgets it.
template <class Owner>
inline const char kOwnerKey = 0;

template <class Owner>
void set_owner(lua_State* L, Owner* owner) {
  lua_pushlightuserdata(L, owner);
  lua_rawsetp(L, LUA_REGISTRYINDEX, &kOwnerKey<Owner>);
}

// The owner set_owner() registered; throws std::logic_error if there is none (an API function
// defined without its owner is a bug of the layer, not of the script).
template <class Owner>
Owner& owner_of(lua_State* L) {
  lua_rawgetp(L, LUA_REGISTRYINDEX, &kOwnerKey<Owner>);
  auto* owner = static_cast<Owner*>(lua_touserdata(L, -1));
  lua_pop(L, 1);
  if (owner == nullptr) throw std::logic_error("a Lua API function without its owner");
  return *owner;
}

// "file:line" of the Lua function `level` frames up (1 = the caller of a C function), from the
// full source name (not Lua's 60-character short_src); "" if there is none.
std::string where(lua_State* L, int level);

// A lua_pcall message handler: the error as a string starting with "file:line: " (added from
// the first Lua frame when the error has none, as error(x, 0) or error({}) give).
int located_message_handler(lua_State* L);
std::string error_message(lua_State* L, int idx);
// "file:line" of the innermost Lua frame with a line, "" if none.
std::string first_lua_location(lua_State* L);

// Lua type name of the value at idx with a short rendering for messages: "string \"30\"".
std::string describe_value(lua_State* L, int idx);

}  // namespace exodyad::script
