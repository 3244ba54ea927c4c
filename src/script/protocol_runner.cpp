// The scheduler: resumes the protocol coroutine and carries out the blocking call it yielded
// with (trial, rest, prompt, wait_cycles) through the host.
#include "script/protocol_runner.hpp"

#include <cctype>
#include <cmath>

#include "script/lua_api.hpp"
#include "script/protocol_session.hpp"
#include "script/virtual_host.hpp"

namespace exodyad::script {
namespace fs = std::filesystem;

const char* to_string(TrialEnd how) {
  switch (how) {
    case TrialEnd::Completed:
      return "completed";
    case TrialEnd::Stopped:
      return "stopped by its callback";
    case TrialEnd::Error:
      return "ended by an error";
    case TrialEnd::Cancelled:
      return "cancelled";
  }
  return "?";
}

PromptMode prompt_mode(bool yes, bool interactive) {
  if (yes) return PromptMode::AssumeYes;
  return interactive ? PromptMode::Ask : PromptMode::Refuse;
}

namespace {

constexpr double kTimeEps = 1e-9;

class Scheduler {
 public:
  Scheduler(ProtocolSession& s, RunResult& r) : s_(s), result_(r) {}

  void run(const fs::path& file) {
    lua_State* L = s_.sandbox.state();
    lua_State* co = lua_newthread(L);
    const int co_ref = luaL_ref(L, LUA_REGISTRYINDEX);  // anchors the coroutine
    (void)co_ref;
    s_.main = co;
    s_.sandbox.load_file(file, nullptr, "protocol");  // throws on a syntax error
    lua_xmove(L, co, 1);
    int nargs = 0;
    for (;;) {
      s_.sandbox.reset_budget();
      s_.pending = PendingCall{};
      int nres = 0;
      const int status = lua_resume(co, L, nargs, &nres);
      if (s_.sandbox.stopped()) return stop_by_sandbox();
      if (status == LUA_OK) return complete();
      if (status != LUA_YIELD) return fail(error_message(co, -1));
      lua_pop(co, nres);
      if (s_.pending.kind == PendingCall::Kind::None)
        return fail(with_where(first_lua_location(co),
                               "coroutine.yield() in the protocol's main flow: only trial, rest, "
                               "prompt and wait_cycles wait for the engine"));
      nargs = 0;
      if (!carry_out(co, nargs)) return;
    }
  }

 private:
  static std::string with_where(const std::string& at, const std::string& msg) {
    return at.empty() ? msg : at + ": " + msg;
  }

  void complete() {
    s_.start();
    result_.status = RunStatus::Completed;
    result_.timeline.end = s_.host.now();
  }
  void fail(const std::string& msg) {
    result_.status = RunStatus::Error;
    result_.error = msg;
    const std::string oom = "not enough memory";
    if (msg.size() >= oom.size() && msg.compare(msg.size() - oom.size(), oom.size(), oom) == 0)
      result_.error += " (a protocol may use at most " +
                       std::to_string(s_.sandbox.options().memory_limit >> 20) + " MB)";
    result_.timeline.end = s_.host.now();
  }
  void cancel() {
    result_.status = RunStatus::Cancelled;
    result_.timeline.end = s_.host.now();
  }
  void stop_by_sandbox() {
    if (s_.host.cancelled()) return cancel();
    fail(s_.sandbox.stop_reason());
  }

  // Waits until t (or a cancellation); false if cancelled.
  bool wait(double t) {
    while (s_.host.now() < t - kTimeEps) {
      if (s_.host.cancelled()) return false;
      s_.host.wait_until(t);
    }
    return !s_.host.cancelled();
  }

  // Carries out the pending call; pushes resume values on co (nargs). False ends the run.
  bool carry_out(lua_State* co, int& nargs) {
    PendingCall& p = s_.pending;
    switch (p.kind) {
      case PendingCall::Kind::Trial:
        return run_trial(co, nargs);
      case PendingCall::Kind::Rest: {
        TimelineEntry e{TimelineEntry::Kind::Rest, s_.host.now(), p.seconds, "", 0,
                        TrialEnd::Completed,       p.where};
        s_.host.begin_rest(p.seconds);
        const bool ok = wait(e.start + p.seconds);
        e.duration = s_.host.now() - e.start;
        s_.timeline.entries.push_back(e);
        if (!ok) cancel();
        return ok;
      }
      case PendingCall::Kind::Prompt: {
        TimelineEntry e{TimelineEntry::Kind::Prompt, s_.host.now(), 0, p.text, 0,
                        TrialEnd::Completed,         p.where};
        const bool ask = s_.options.prompts == PromptMode::Ask;
        const auto answer = s_.host.prompt(p.text, ask);
        e.duration = s_.host.now() - e.start;
        s_.timeline.entries.push_back(e);
        if (!answer || s_.host.cancelled()) {
          cancel();
          return false;
        }
        lua_pushlstring(co, answer->data(), answer->size());
        nargs = 1;
        return true;
      }
      case PendingCall::Kind::WaitCycles:
        return wait_cycles(co, nargs);
      case PendingCall::Kind::None:
        break;
    }
    return false;
  }

  bool wait_cycles(lua_State* co, int& nargs) {
    const PendingCall& p = s_.pending;
    TimelineEntry e{TimelineEntry::Kind::WaitCycles,
                    s_.host.now(),
                    0,
                    std::to_string(p.cycles) + (p.cycles == 1 ? " gait cycle" : " gait cycles"),
                    0,
                    TrialEnd::Completed,
                    p.where};
    const std::uint64_t first = s_.host.heel_strikes_of_a();
    const double deadline = e.start + p.seconds;
    for (;;) {
      const std::uint64_t seen = s_.host.heel_strikes_of_a() - first;
      if (seen >= static_cast<std::uint64_t>(p.cycles)) break;
      if (s_.host.now() >= deadline - kTimeEps) {
        s_.sandbox.pending_error = p.where + ": wait_cycles(" + std::to_string(p.cycles) +
                                   "): only " + std::to_string(seen) + " heel strike" +
                                   (seen == 1 ? "" : "s") + " of user A in " +
                                   detail::format_number(p.seconds) + " s (is user A walking?)";
        break;
      }
      if (!wait(std::min(deadline, s_.host.now() + s_.options.poll_period))) {
        cancel();
        return false;
      }
    }
    e.duration = s_.host.now() - e.start;
    s_.timeline.entries.push_back(e);
    lua_pushnumber(co, e.duration);
    nargs = 1;
    return true;
  }

  // Calls the trial's each= callback on the main thread with the state() table. Returns false
  // with `error` set, or true with `stop` set when it returned false.
  bool call_each(int ref, bool& stop, std::string& error) {
    lua_State* L = s_.sandbox.state();
    const int base = lua_gettop(L);
    lua_pushcfunction(L, &located_message_handler);
    const int handler = lua_gettop(L);
    lua_rawgeti(L, LUA_REGISTRYINDEX, ref);
    lua_pushcfunction(L, state_function());
    int status = lua_pcall(L, 0, 1, handler);
    s_.sandbox.reset_budget();
    if (status == LUA_OK) status = lua_pcall(L, 1, 1, handler);
    if (s_.sandbox.stopped()) {
      error = s_.sandbox.stop_reason();
    } else if (status != LUA_OK) {
      error = lua_tostring(L, -1) ? lua_tostring(L, -1) : "error in each=";
    } else {
      stop = lua_type(L, -1) == LUA_TBOOLEAN && !lua_toboolean(L, -1);
    }
    lua_settop(L, base);
    return error.empty();
  }

  bool run_trial(lua_State* /*co*/, int& nargs) {
    PendingCall p = std::move(s_.pending);
    const TrialSpec& spec = p.trial;
    s_.timeline.trials.push_back(spec);
    TimelineEntry e{TimelineEntry::Kind::Trial,
                    s_.host.now(),
                    0,
                    spec.name,
                    static_cast<int>(s_.timeline.trials.size()),
                    TrialEnd::Completed,
                    p.where};
    s_.host.begin_trial(spec);
    const double t0 = s_.host.now();
    const double t_end = t0 + spec.duration;
    TrialEnd how = TrialEnd::Completed;
    std::string error;
    for (long k = 1;; ++k) {
      double target = t_end;
      const double next = t0 + static_cast<double>(k) * spec.every;
      const bool callback_due = spec.has_callback && next < t_end - kTimeEps;
      if (callback_due) target = next;
      if (!wait(target)) {
        how = TrialEnd::Cancelled;
        break;
      }
      if (!callback_due) break;
      bool stop = false;
      if (!call_each(p.each_ref, stop, error)) {
        how = s_.host.cancelled() ? TrialEnd::Cancelled : TrialEnd::Error;
        break;
      }
      if (stop) {
        how = TrialEnd::Stopped;
        break;
      }
    }
    s_.host.end_trial(how);
    if (p.each_ref != LUA_NOREF) luaL_unref(s_.sandbox.state(), LUA_REGISTRYINDEX, p.each_ref);
    e.duration = s_.host.now() - e.start;
    e.end = how;
    s_.timeline.entries.push_back(e);
    if (how == TrialEnd::Cancelled) {
      cancel();
      return false;
    }
    if (how == TrialEnd::Error) {
      fail(error + " (in the each= callback of trial '" + spec.name + "' at t = " +
           detail::format_number(s_.host.now() - t0) + " s; the trial was ended safely)");
      return false;
    }
    lua_pushstring(s_.main, how == TrialEnd::Stopped ? "stopped" : "completed");
    nargs = 1;
    return true;
  }

  ProtocolSession& s_;
  RunResult& result_;
};

}  // namespace

RunResult run_protocol(const fs::path& file, ProtocolHost& host, const RunOptions& options) {
  RunResult result;
  Timeline& t = result.timeline;
  t.hardware = host.hardware_limits();
  t.limits = t.hardware;
  t.protocol.file = Sandbox::display_name(file);
  t.protocol.name = file.stem().string();
  try {
    SandboxOptions so = options.sandbox;
    so.interrupted = [&host] { return host.cancelled(); };
    so.included = [&host, also = options.sandbox.included](const std::string& f,
                                                           const std::string& text) {
      host.included(f, text);
      if (also) also(f, text);
    };
    const fs::path dir = file.parent_path().empty() ? fs::path(".") : file.parent_path();
    Sandbox sandbox(dir, so);
    ProtocolSession session(sandbox, host, options, t);
    session.hardware = t.hardware;
    session.effective = t.hardware;
    set_owner(sandbox.state(), &session);
    define_protocol_api(sandbox);
    if (options.on_sandbox) options.on_sandbox(sandbox);
    Scheduler scheduler(session, result);
    scheduler.run(file);
  } catch (const ScriptError& e) {
    result.status = RunStatus::Error;
    result.error = e.what();
  } catch (const std::exception& e) {
    result.status = RunStatus::Error;
    result.error = t.protocol.file + ": " + e.what();
  }
  return result;
}

RunResult run_checked(const fs::path& file, ProtocolHost& host, const RunOptions& options) {
  VirtualHost::Options vo;
  vo.limits = host.hardware_limits();
  VirtualHost dry(vo);
  RunOptions dry_options = options;
  if (dry_options.prompts == PromptMode::Ask) dry_options.prompts = PromptMode::AssumeYes;
  dry_options.sandbox.print = [](std::string_view) {};
  RunResult r = run_protocol(file, dry, dry_options);
  if (r.status != RunStatus::Completed) {
    r.dry_run = true;
    return r;
  }
  return run_protocol(file, host, options);
}

}  // namespace exodyad::script
