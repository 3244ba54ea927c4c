// The protocol language: protocol{}, trial{}, rest(), prompt(), mark(), state(), wait_cycles(),
// now() (and the coupling constructors of coupling_spec.cpp). Values arrive in therapists' units
// and leave in SI; every check names file:line of the call and the key.
#include <cctype>
#include <cmath>
#include <filesystem>
#include <numbers>

#include "log/event.hpp"
#include "script/coupling_spec.hpp"
#include "script/lua_api.hpp"
#include "script/protocol_session.hpp"
#include "script/text.hpp"

namespace exodyad::script {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// ---- protocol{} ---------------------------------------------------------------------------

struct ProtocolArgs {
  std::optional<std::string> name, description;
  int discard_cycles = 2;
  SafetyLimits limits;
};

NumberSpec discard_spec(std::optional<double> fallback, std::string default_doc) {
  NumberSpec s;
  s.integer = true;
  s.min = 0;
  s.max = 100;
  s.unit = "cycles";
  s.fallback = fallback;
  s.default_doc = std::move(default_doc);
  s.hints = {"discard", "skip_cycles", "discard_gait_cycles"};
  return s;
}

Schema<ProtocolArgs> protocol_schema() {
  Schema<ProtocolArgs> s("protocol{}");
  s.string("name", false, "the file's name without .lua", "the protocol's name (for the log)",
           [](ProtocolArgs& p, const std::string& v) { p.name = v; });
  s.string("description", false, "none", "what the protocol is for (one line or a paragraph)",
           [](ProtocolArgs& p, const std::string& v) { p.description = v; });
  s.number("discard_cycles", discard_spec(2, ""),
           "gait cycles of user A the analysis skips at the start of each trial (the paper: 2)",
           [](ProtocolArgs& p, double v) { p.discard_cycles = static_cast<int>(v); });
  s.table<SafetyLimits>("limits", limits_schema(LimitsDoc::Protocol),
                        "safety limits: each may only tighten the hardware description's",
                        [](ProtocolArgs& p) -> SafetyLimits& { return p.limits; });
  return s;
}

void expect_one_table(lua_State* L, const std::string& name, const std::string& at) {
  if (lua_gettop(L) != 1 || lua_type(L, 1) != LUA_TTABLE)
    throw ScriptError(at, name + " takes one table: " + name + "{ key = value, ... } (got " +
                              describe_value(L, 1) + ")");
}

int protocol_body(lua_State* L) {
  ProtocolSession& s = ProtocolSession::of(L);
  const std::string at = where(L, 1);
  s.require_main_flow(L, "protocol{}", at);
  if (s.declared)
    throw ScriptError(at, "protocol{} given twice (first at " + s.timeline.protocol.where +
                              "); an included file must not declare its own");
  if (s.started)
    throw ScriptError(at,
                      "protocol{} must come before the first trial, rest, prompt, mark or "
                      "wait_cycles");
  expect_one_table(L, "protocol", at);
  static const Schema<ProtocolArgs> schema = protocol_schema();
  ProtocolArgs args;
  args.limits = s.hardware;  // absent limits keep the hardware's values
  const ReadContext ctx{L, at, "protocol{}"};
  schema.read(ctx, 1, args);
  check_tightens(s.hardware, args.limits, at, "protocol{}");
  if (auto reason = validate(args.limits)) ctx.fail("", *reason);
  ProtocolInfo& info = s.timeline.protocol;
  if (args.name) {
    if (args.name->empty()) ctx.fail("name", "must not be empty");
    info.name = *args.name;
  }
  if (args.description) info.description = *args.description;
  info.discard_cycles = args.discard_cycles;
  info.where = at;
  s.effective = args.limits;
  s.declared = true;
  return 0;
}

// Hands the call to the scheduler: the protocol coroutine yields (the stack is emptied so that
// the call returns what the scheduler resumes with).
int yield_to_scheduler(lua_State* L, ProtocolSession& s, PendingCall call) {
  s.start();
  s.pending = std::move(call);
  lua_settop(L, 0);
  return kYieldToScheduler;
}

PendingCall call_of(PendingCall::Kind kind, const std::string& at) {
  PendingCall c;
  c.kind = kind;
  c.where = at;
  return c;
}

// ---- trial{} ------------------------------------------------------------------------------

Schema<VisualFeedback> feedback_schema() {
  Schema<VisualFeedback> s("feedback");
  s.choice("user", {"A", "B"}, "A", "who sees the feedback (the paper: A)",
           [](VisualFeedback& f, const std::string& v) { f.user = v == "B" ? User::B : User::A; });
  s.choice("leg", {"left", "right"}, "left", "whose ankle is shown (the paper: the left)",
           [](VisualFeedback& f, const std::string& v) {
             f.leg = v == "right" ? model::Leg::Right : model::Leg::Left;
           });
  Schema<VisualFeedback> scale("scale");
  NumberSpec factor;
  factor.min = 0;
  factor.min_exclusive = true;
  factor.max = 3;
  factor.fallback = 1;
  scale.number("x", factor, "factor of the reference ankle displacement, horizontal (1.35: +35 %)",
               [](VisualFeedback& f, double v) { f.scale[0] = v; });
  scale.number("y", factor, "factor of the reference ankle displacement, vertical (1.20: +20 %)",
               [](VisualFeedback& f, double v) { f.scale[1] = v; });
  s.table<VisualFeedback>("scale", scale, "scaling of the desired ankle trajectory (hip-centred)",
                          [](VisualFeedback& f) -> VisualFeedback& { return f; });
  return s;
}

struct TrialArgs {
  TrialSpec spec;
  const CouplingSpec* coupling = nullptr;
  bool has_each = false, every_given = false, discard_given = false;
};

Schema<TrialArgs> trial_schema() {
  Schema<TrialArgs> s("trial{}");
  s.string("name", true, "", "the trial's name: letters, digits, _ . - (names its log file)",
           [](TrialArgs& t, const std::string& v) { t.spec.name = v; });
  s.string("description", false, "none", "what the trial is",
           [](TrialArgs& t, const std::string& v) { t.spec.description = v; });
  NumberSpec duration;
  duration.unit = "s";
  duration.min = 0;
  duration.min_exclusive = true;
  duration.max = 86400;
  duration.required = true;
  duration.hints = {"length", "time", "seconds"};
  s.number("duration", duration, "how long the trial lasts (the paper: 60 s)",
           [](TrialArgs& t, double v) { t.spec.duration = v; });
  s.custom("coupling", "coupling", "none()", "none(), joint{...}, task{...} or asymmetric{...}",
           [](TrialArgs& t, const ReadContext& c, int idx, const std::string& path) {
             t.coupling = to_coupling(c.L, idx);
             if (!t.coupling)
               c.fail(path,
                      "expected a coupling: none(), joint{...}, task{...} or asymmetric{...} "
                      "(got " +
                          describe_value(c.L, idx) +
                          (lua_type(c.L, idx) == LUA_TTABLE ? "; write coupling = joint{ K = ... }"
                                                            : "") +
                          ")");
           },
           false, {"connection", "spring"});
  // Only read when given: giving the table turns the feedback on, its keys refine it.
  s.table<VisualFeedback>(
      "feedback", feedback_schema(),
      "visual feedback of a desired ankle trajectory (default: none)",
      [](TrialArgs& t) -> VisualFeedback& { return t.spec.feedback.emplace(); });
  NumberSpec every;
  every.unit = "s";
  every.min = 0.01;
  every.max = 3600;
  every.default_doc = "1";
  s.number("every", every, "period of the each= callback", [](TrialArgs& t, double v) {
    t.spec.every = v;
    t.every_given = true;
  });
  s.custom("each", "function", "none",
           "function(state) called every `every` s on the script thread; returning false ends the "
           "trial early",
           [](TrialArgs& t, const ReadContext& c, int idx, const std::string& path) {
             if (lua_type(c.L, idx) != LUA_TFUNCTION)
               c.fail(path, "expected a function(state), got " + describe_value(c.L, idx));
             t.has_each = true;
           },
           false, {"callback", "every_fn", "on_tick"});
  s.number("discard_cycles", discard_spec(std::nullopt, "the protocol's discard_cycles"),
           "gait cycles of user A the analysis skips at the start of this trial",
           [](TrialArgs& t, double v) {
             t.spec.discard_cycles = static_cast<int>(v);
             t.discard_given = true;
           });
  return s;
}

bool valid_trial_name(const std::string& n) {
  if (n.empty() || n.size() > 64) return false;
  for (char c : n)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-' && c != '.')
      return false;
  return true;
}

const Schema<TrialArgs>& trial_reader() {
  static const Schema<TrialArgs> schema = trial_schema();
  return schema;
}

int trial_body(lua_State* L) {
  ProtocolSession& s = ProtocolSession::of(L);
  const std::string at = where(L, 1);
  s.require_main_flow(L, "trial{}", at);
  expect_one_table(L, "trial", at);
  std::string subject = "trial{}";
  {
    const int v = detail::push_field(L, 1, "name");
    if (lua_type(L, v) == LUA_TSTRING) subject = "trial '" + std::string(lua_tostring(L, v)) + "'";
    lua_pop(L, 1);
  }
  const ReadContext ctx{L, at, subject};
  TrialArgs args;
  trial_reader().read(ctx, 1, args);
  TrialSpec& spec = args.spec;
  if (!valid_trial_name(spec.name))
    ctx.fail("name", "\"" + spec.name +
                         "\" is not a valid trial name: 1 to 64 letters, digits, '_', '.' or '-' "
                         "(it names the trial's log file)");
  for (const auto& [name, first] : s.trial_names)
    if (name == spec.name) ctx.fail("name", "'" + name + "' is already a trial (at " + first + ")");
  if (args.every_given && !args.has_each)
    ctx.fail("every", "given without each (the function to call every `every` seconds)");
  CouplingSpec none;
  const CouplingSpec& c = args.coupling ? *args.coupling : none;
  spec.coupling = check_coupling(c, s.effective, s.hardware, ctx);
  spec.coupling_summary = summarize(c);
  if (!args.discard_given) spec.discard_cycles = s.timeline.protocol.discard_cycles;
  spec.has_callback = args.has_each;
  if (args.has_each && !args.every_given) spec.every = 1.0;
  spec.where = at;
  spec.index = static_cast<int>(s.trial_names.size()) + 1;

  PendingCall call = call_of(PendingCall::Kind::Trial, at);
  if (args.has_each) {
    detail::push_field(L, 1, "each");
    call.each_ref = luaL_ref(L, LUA_REGISTRYINDEX);
  }
  s.trial_names.emplace_back(spec.name, at);
  call.trial = std::move(spec);
  return yield_to_scheduler(L, s, std::move(call));
}

// ---- rest, prompt, mark, now, state, wait_cycles -----------------------------------------------

double seconds_arg(lua_State* L, const std::string& call, const std::string& at, double max) {
  if (lua_gettop(L) != 1 || lua_type(L, 1) != LUA_TNUMBER)
    throw ScriptError(at, call + " takes a number of seconds, got " + describe_value(L, 1));
  const double v = lua_tonumber(L, 1);
  if (!std::isfinite(v) || !(v > 0) || v > max) {
    const auto [value, bound] = detail::format_apart(v, max);
    throw ScriptError(
        at, call + ": " + value + " s is out of range: must be > 0 and <= " + bound + " s");
  }
  return v;
}

int rest_body(lua_State* L) {
  ProtocolSession& s = ProtocolSession::of(L);
  const std::string at = where(L, 1);
  s.require_main_flow(L, "rest()", at);
  PendingCall call = call_of(PendingCall::Kind::Rest, at);
  call.seconds = seconds_arg(L, "rest(seconds)", at, 86400);
  return yield_to_scheduler(L, s, std::move(call));
}

// The text of prompt() and mark() becomes an event of events.csv, whose text field holds
// kEventTextBytes bytes: a longer text is refused rather than cut in the log.
constexpr std::size_t kEventTextBytes = sizeof(log::Event::text) - 1;

std::string text_arg(lua_State* L, const std::string& call, const std::string& at,
                     bool lines_allowed) {
  if (lua_gettop(L) != 1 || lua_type(L, 1) != LUA_TSTRING)
    throw ScriptError(at, call + " takes one string, got " + describe_value(L, 1));
  size_t n = 0;
  const char* s = lua_tolstring(L, 1, &n);
  std::string text(s, n);
  if (text.empty()) throw ScriptError(at, call + ": the text must not be empty");
  if (auto why = unrecordable(text)) throw ScriptError(at, call + ": the text " + *why);
  if (!lines_allowed && text.find_first_of("\t\n") != std::string::npos)
    throw ScriptError(at, call + ": the text must be one line (it holds a " +
                              (text.find('\n') != std::string::npos ? "newline" : "tab") + ")");
  if (text.size() > kEventTextBytes)
    throw ScriptError(at, call + ": the text has " + std::to_string(text.size()) +
                              " bytes; the session log keeps at most " +
                              std::to_string(kEventTextBytes) + " bytes of an event's text");
  return text;
}

int prompt_body(lua_State* L) {
  ProtocolSession& s = ProtocolSession::of(L);
  const std::string at = where(L, 1);
  s.require_main_flow(L, "prompt()", at);
  const std::string text = text_arg(L, "prompt(text)", at, true);
  if (s.options.prompts == PromptMode::Refuse)
    throw ScriptError(at, "prompt(\"" + text.substr(0, 40) + (text.size() > 40 ? "..." : "") +
                              "\"): nobody can answer: the run is not interactive (no terminal "
                              "on stdin); pass --yes to answer every prompt automatically");
  PendingCall call = call_of(PendingCall::Kind::Prompt, at);
  call.text = text;
  return yield_to_scheduler(L, s, std::move(call));
}

int mark_body(lua_State* L) {
  ProtocolSession& s = ProtocolSession::of(L);
  const std::string at = where(L, 1);
  const std::string label = text_arg(L, "mark(label)", at, false);
  s.start();
  s.host.mark(label);
  TimelineEntry e;
  e.kind = TimelineEntry::Kind::Mark;
  e.start = s.host.now();
  e.text = label;
  e.where = at;
  s.timeline.entries.push_back(std::move(e));
  return 0;
}

int now_body(lua_State* L) {
  if (lua_gettop(L) != 0) throw ScriptError(where(L, 1), "now() takes no arguments");
  lua_pushnumber(L, ProtocolSession::of(L).host.now());
  return 1;
}

constexpr const char* kJointKeys[4] = {"hip_left", "knee_left", "hip_right", "knee_right"};

void push_joints(lua_State* L, const Vec4& v, double scale) {
  lua_createtable(L, 0, 4);
  for (int j = 0; j < 4; ++j) {
    lua_pushnumber(L, v[j] / scale);
    lua_setfield(L, -2, kJointKeys[j]);
  }
}

const char* contact_name(model::Contact c) {
  switch (c) {
    case model::Contact::Flying:
      return "flying";
    case model::Contact::LeftStance:
      return "left_stance";
    case model::Contact::RightStance:
      return "right_stance";
    case model::Contact::DoubleStance:
      return "double_stance";
  }
  return "?";
}

void push_user(lua_State* L, const UserLiveState& u) {
  lua_createtable(L, 0, 8);
  lua_pushstring(L, u.dead_man.c_str());
  lua_setfield(L, -2, "dead_man");
  lua_pushstring(L, u.estop.c_str());
  lua_setfield(L, -2, "estop");
  lua_pushstring(L, contact_name(u.gait.contact));
  lua_setfield(L, -2, "contact");
  lua_pushnumber(L, u.gait.stance_factor);
  lua_setfield(L, -2, "stance_factor");
  lua_pushinteger(L, static_cast<lua_Integer>(u.heel_strikes));
  lua_setfield(L, -2, "heel_strikes");
  push_joints(L, u.q, kDeg);
  lua_setfield(L, -2, "angles_deg");
  push_joints(L, u.tau_int_rms, 1);
  lua_setfield(L, -2, "interaction_rms");
  lua_createtable(L, 0, 8);
  push_joints(L, u.coupling.joint.K, 1);
  lua_setfield(L, -2, "K");
  push_joints(L, u.coupling.joint.C, 1);
  lua_setfield(L, -2, "C");
  push_joints(L, u.coupling.joint.q0, kDeg);
  lua_setfield(L, -2, "neutral_deg");
  const char* task[4] = {"Kx", "Ky", "Cx", "Cy"};
  const double values[4] = {u.coupling.task.K[0], u.coupling.task.K[1], u.coupling.task.C[0],
                            u.coupling.task.C[1]};
  for (int i = 0; i < 4; ++i) {
    lua_pushnumber(L, values[i]);
    lua_setfield(L, -2, task[i]);
  }
  lua_createtable(L, 0, 2);
  lua_pushnumber(L, u.coupling.task.r0[0] * 100);
  lua_setfield(L, -2, "x");
  lua_pushnumber(L, u.coupling.task.r0[1] * 100);
  lua_setfield(L, -2, "y");
  lua_setfield(L, -2, "neutral_cm");
  lua_setfield(L, -2, "coupling");
}

int state_body(lua_State* L) {
  if (lua_gettop(L) != 0) throw ScriptError(where(L, 1), "state() takes no arguments");
  const LiveState st = ProtocolSession::of(L).host.live_state();
  lua_createtable(L, 0, 6);
  lua_pushnumber(L, st.time);
  lua_setfield(L, -2, "time");
  lua_createtable(L, static_cast<int>(st.faults.size()), 0);
  for (std::size_t i = 0; i < st.faults.size(); ++i) {
    lua_pushstring(L, st.faults[i].c_str());
    lua_rawseti(L, -2, static_cast<lua_Integer>(i + 1));
  }
  lua_setfield(L, -2, "faults");
  if (!st.trial.empty()) {
    lua_pushstring(L, st.trial.c_str());
    lua_setfield(L, -2, "trial");
    lua_pushnumber(L, st.trial_time);
    lua_setfield(L, -2, "trial_time");
  }
  push_user(L, st.a);
  lua_setfield(L, -2, "A");
  push_user(L, st.b);
  lua_setfield(L, -2, "B");
  return 1;
}

int wait_cycles_body(lua_State* L) {
  ProtocolSession& s = ProtocolSession::of(L);
  const std::string at = where(L, 1);
  s.require_main_flow(L, "wait_cycles()", at);
  const int n = lua_gettop(L);
  if (n < 1 || n > 2 || !lua_isinteger(L, 1))
    throw ScriptError(at, "wait_cycles(n [, timeout_s]) takes a whole number of gait cycles, got " +
                              describe_value(L, 1));
  const lua_Integer cycles = lua_tointeger(L, 1);
  if (cycles < 1 || cycles > 1000)
    throw ScriptError(at, "wait_cycles(" + std::to_string(cycles) + "): must be 1 to 1000 cycles");
  double timeout = 60;
  if (n == 2) {
    if (lua_type(L, 2) != LUA_TNUMBER)
      throw ScriptError(
          at, "wait_cycles: the timeout must be a number of seconds, got " + describe_value(L, 2));
    timeout = lua_tonumber(L, 2);
    if (!(timeout > 0) || timeout > 3600) {
      const auto [value, bound] = detail::format_apart(timeout, 3600);
      throw ScriptError(at, "wait_cycles: timeout " + value +
                                " s is out of range: must be > 0 and <= " + bound + " s");
    }
  }
  PendingCall call = call_of(PendingCall::Kind::WaitCycles, at);
  call.cycles = static_cast<int>(cycles);
  call.seconds = timeout;
  return yield_to_scheduler(L, s, std::move(call));
}

}  // namespace

ProtocolSession& ProtocolSession::of(lua_State* L) { return owner_of<ProtocolSession>(L); }

void ProtocolSession::start() {
  if (started) return;
  started = true;
  timeline.limits = effective;
  host.begin_protocol(timeline.protocol, effective);
}

void ProtocolSession::require_main_flow(lua_State* L, const std::string& call,
                                        const std::string& at) const {
  if (L != main)
    throw ScriptError(at, call +
                              " can only be called from the protocol's main flow (not from a "
                              "trial's each= callback or a coroutine)");
}

lua_CFunction state_function() { return &guarded<state_body>; }

void define_protocol_api(Sandbox& sandbox) {
  define_coupling_api(sandbox);
  sandbox.define("protocol", &guarded<protocol_body>);
  sandbox.define("trial", &guarded<trial_body>);
  sandbox.define("rest", &guarded<rest_body>);
  sandbox.define("prompt", &guarded<prompt_body>);
  sandbox.define("mark", &guarded<mark_body>);
  sandbox.define("now", &guarded<now_body>);
  sandbox.define("state", &guarded<state_body>);
  sandbox.define("wait_cycles", &guarded<wait_cycles_body>);
}

std::vector<FunctionDoc> protocol_functions() {
  return {
      {"protocol", "protocol{ name=, description=, discard_cycles=, limits= }",
       "metadata and safety limits (at most once, before anything reaches the engine)", false},
      {"trial", "trial{ name=, duration=, coupling=, feedback=, every=, each=, ... }",
       "runs one timed trial; the coupling ramps in, and back to none at its end", true},
      {"rest", "rest(seconds)", "waits in transparency (no coupling)", true},
      {"prompt", "prompt(text)", "waits for the operator's answer (returns it)", true},
      {"mark", "mark(label)", "writes an event to the session's log", false},
      {"now", "now()", "the engine's clock, s since the session began", false},
      {"state", "state()", "the live state as a table", false},
      {"wait_cycles", "wait_cycles(n [, timeout_s])", "waits for n heel strikes of user A", true},
      {"include", "include(path)", "runs a Lua file of the protocol's folder, returns its values",
       false},
      {"none", "none()", "no coupling: haptic transparency", false},
      {"joint", "joint{ K=, C=, neutral_deg=, hip=, knee=, left=, right=, direction= }",
       "joint-space spring and damper between the users' joints", false},
      {"task", "task{ Kx=, Ky=, Cx=, Cy=, neutral_cm=, direction= }",
       "task-space spring and damper between the swing ankles (single stance)", false},
      {"asymmetric", "asymmetric{ on_a=, on_b= }", "a different coupling acting on each user",
       false},
  };
}

std::vector<FieldDoc> protocol_fields() { return protocol_schema().fields(); }
std::vector<FieldDoc> trial_fields() { return trial_schema().fields(); }

}  // namespace exodyad::script
