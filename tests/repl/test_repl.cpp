// The REPL's vocabulary parser, its parameter keys, the change rules (limits, step, ramp time)
// and how it prints Lua values. Expected values are worked out by hand from the rules and the
// coupling layer's default ramp rates (50 Nm/rad per s, 20 Nms/rad per s, 15 deg/s, 250 N/m per
// s) and limits (K <= 100 Nm/rad, C <= 40 Nms/rad, |neutral| <= 30 deg).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <numbers>
#include <sstream>
#include <string>

#include "hardware/hardware.hpp"
#include "host/engine_host.hpp"
#include "repl/repl_commands.hpp"
#include "repl/repl_lua.hpp"
#include "repl/repl_params.hpp"
#include "script/errors.hpp"
#include "script/lua_api.hpp"
#include "script/sandbox.hpp"
#include "script/script_test_support.hpp"

namespace exodyad::script {
namespace {

using coupling::CouplingSettings;
using coupling::Direction;
using coupling::Space;
constexpr double kDeg = std::numbers::pi / 180.0;

std::string refusal_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ScriptError& e) {
    return e.reason();
  }
  return "(not refused)";
}

// ---- vocabulary
// ----------------------------------------------------------------------------------

TEST(ReplCommands, BareWordsAreCommandsAndAnythingElseIsLua) {
  EXPECT_EQ(parse_repl_command("help").kind, ReplCommandKind::kHelp);
  EXPECT_EQ(parse_repl_command("  state \t").kind, ReplCommandKind::kState);
  EXPECT_EQ(parse_repl_command("coupling").kind, ReplCommandKind::kCoupling);
  EXPECT_EQ(parse_repl_command("keys").kind, ReplCommandKind::kKeys);
  EXPECT_EQ(parse_repl_command("off").kind, ReplCommandKind::kOff);
  EXPECT_EQ(parse_repl_command("quit").kind, ReplCommandKind::kQuit);
  EXPECT_EQ(parse_repl_command("exit").kind, ReplCommandKind::kQuit);
  // Lua that starts with a command word.
  EXPECT_EQ(parse_repl_command("state()").kind, ReplCommandKind::kLua);
  EXPECT_EQ(parse_repl_command("state().A.angles_deg").kind, ReplCommandKind::kLua);
  EXPECT_EQ(parse_repl_command("coupling = 3").kind, ReplCommandKind::kLua);
  EXPECT_EQ(parse_repl_command("set(\"hip.K\", 40)").kind, ReplCommandKind::kLua);
  EXPECT_EQ(parse_repl_command("mark(\"x\")").kind, ReplCommandKind::kLua);
  EXPECT_EQ(parse_repl_command("helper = 1").kind, ReplCommandKind::kLua);
  EXPECT_EQ(parse_repl_command("1 + 2").kind, ReplCommandKind::kLua);
  EXPECT_EQ(parse_repl_command("").kind, ReplCommandKind::kLua);
}

TEST(ReplCommands, SetTakesAKeyAndAValueWithOrWithoutEquals) {
  for (const char* line : {"set hip.K 40", "set  hip.K   40 ", "set hip.K = 40", "set hip.K=40"}) {
    const ReplCommand c = parse_repl_command(line);
    EXPECT_EQ(c.kind, ReplCommandKind::kSet) << line;
    EXPECT_EQ(c.key, "hip.K") << line;
    EXPECT_EQ(c.value, "40") << line;
  }
  const ReplCommand d = parse_repl_command("set direction b_follows_a");
  EXPECT_EQ(d.key, "direction");
  EXPECT_EQ(d.value, "b_follows_a");
  EXPECT_NE(refusal_of([] { parse_repl_command("set hip.K"); }).find("usage: set KEY VALUE"),
            std::string::npos);
  EXPECT_NE(refusal_of([] { parse_repl_command("set"); }).find("usage: set KEY VALUE"),
            std::string::npos);
  EXPECT_NE(refusal_of([] { parse_repl_command("set hip.K 40 50"); }).find("usage"),
            std::string::npos);
}

TEST(ReplCommands, MarkKeepsItsWholeText) {
  const ReplCommand c = parse_repl_command("mark  user B stumbled ");
  EXPECT_EQ(c.kind, ReplCommandKind::kMark);
  EXPECT_EQ(c.value, "user B stumbled");
  EXPECT_NE(refusal_of([] { parse_repl_command("mark"); }).find("usage: mark TEXT"),
            std::string::npos);
}

TEST(ReplCommands, NumbersAreTheWholeText) {
  EXPECT_EQ(parse_number("40"), 40.0);
  EXPECT_EQ(parse_number(" -2.5 "), -2.5);
  EXPECT_EQ(parse_number("1e2"), 100.0);
  EXPECT_FALSE(parse_number("4O"));
  EXPECT_FALSE(parse_number("40Nm"));
  EXPECT_FALSE(parse_number(""));
}

TEST(ReplCommands, HelpHasOneLinePerCommandWord) {
  for (const std::string& w : repl_command_words()) {
    if (w == "exit") continue;  // documented on quit's line
    bool found = false;
    for (const ReplCommandDoc& d : repl_command_docs())
      found = found || std::string(d.usage).rfind(w, 0) == 0;
    EXPECT_TRUE(found) << w;
  }
  for (const ReplCommandDoc& d : repl_command_docs())
    EXPECT_EQ(std::string(d.doc).find('\n'), std::string::npos) << d.usage;
}

// ---- keys ---------------------------------------------------------------------------------------

TEST(ReplParams, KeysSelectTheJointsOfJointAndTheAxesOfTask) {
  const ParamKey hip = parse_param_key("hip.K");
  EXPECT_EQ(hip.quantity, ParamQuantity::kJointK);
  EXPECT_EQ(hip.joints, (std::array<bool, 4>{true, false, true, false}));
  const ParamKey lk = parse_param_key("left.knee.C");
  EXPECT_EQ(lk.quantity, ParamQuantity::kJointC);
  EXPECT_EQ(lk.joints, (std::array<bool, 4>{false, true, false, false}));
  EXPECT_EQ(parse_param_key("K").joints, (std::array<bool, 4>{true, true, true, true}));
  const ParamKey rn = parse_param_key("right.neutral_deg");
  EXPECT_EQ(rn.quantity, ParamQuantity::kJointNeutral);
  EXPECT_EQ(rn.joints, (std::array<bool, 4>{false, false, true, true}));
  const ParamKey ky = parse_param_key("Ky");
  EXPECT_EQ(ky.quantity, ParamQuantity::kTaskK);
  EXPECT_EQ(ky.axis, 1);
  EXPECT_EQ(parse_param_key("neutral_cm.x").quantity, ParamQuantity::kTaskNeutral);
  EXPECT_EQ(parse_param_key("direction").quantity, ParamQuantity::kDirection);
  // Every listed key parses.
  for (const std::string& k : param_key_names()) EXPECT_NO_THROW(parse_param_key(k)) << k;
}

TEST(ReplParams, UnknownKeysSuggestTheClosestOne) {
  const std::string why = refusal_of([] { parse_param_key("hip.k"); });
  EXPECT_NE(why.find("unknown parameter 'hip.k'"), std::string::npos) << why;
  EXPECT_NE(why.find("did you mean 'hip.K'?"), std::string::npos) << why;
  EXPECT_NE(refusal_of([] { parse_param_key("left.hip.stiffnes"); }).find("unknown parameter"),
            std::string::npos);
  EXPECT_NE(refusal_of([] { parse_param_key("hip.left.K"); }).find("unknown parameter"),
            std::string::npos);  // side before joint, as in joint{ left = { hip = ... } }
}

// ---- change rules ------------------------------------------------------------------------------

struct Rules {
  SafetyLimits hw;
  SafetyLimits effective = hw;
  ChangeRules rules() const { return ChangeRules{effective, hw, 0.5, std::nullopt}; }
};

CouplingSettings joint_k(double hip, double knee) {
  CouplingSettings s;
  s.space = Space::Joint;
  s.gains.joint.K << hip, knee, hip, knee;
  return s;
}

TEST(ReplParams, FromNoneAJointGainMakesAJointCouplingRampedAtItsRate) {
  const Rules r;
  const ParamChange c = plan_change(CouplingSettings{}, parse_param_key("hip.K"), 40, r.rules());
  EXPECT_FALSE(c.no_change);
  EXPECT_EQ(c.target.space, Space::Joint);
  EXPECT_EQ(c.target.direction, Direction::Bidirectional);
  EXPECT_EQ(c.target.gains.joint.K, (model::Vec4() << 40, 0, 40, 0).finished());
  EXPECT_DOUBLE_EQ(c.ramp_time, 40.0 / 50.0);  // 40 Nm/rad at 50 Nm/rad per s
  EXPECT_EQ(c.shown, "hip.K 0 -> 40 Nm/rad (ramp 0.8 s)");
}

TEST(ReplParams, StepsAreRelativeToTheAppliedValue) {
  const Rules r;
  // 40 -> 60 is exactly 50 %: allowed.
  const ParamChange up = plan_change(joint_k(40, 0), parse_param_key("hip.K"), 60, r.rules());
  EXPECT_EQ(up.target.gains.joint.K[0], 60);
  EXPECT_DOUBLE_EQ(up.ramp_time, 20.0 / 50.0);
  // 40 -> 61 is 52.5 %.
  const std::string why =
      refusal_of([&] { plan_change(joint_k(40, 0), parse_param_key("hip.K"), 61, r.rules()); });
  EXPECT_NE(why.find("hip.K 40 -> 61 Nm/rad is a step of 52.5 % of its applied value"),
            std::string::npos)
      << why;
  EXPECT_NE(why.find("at most 50 % per change (--max-step 0.5)"), std::string::npos) << why;
  // Down by more than half is refused as well (the ramp is no excuse for a typo).
  EXPECT_NE(refusal_of([&] {
              plan_change(joint_k(40, 0), parse_param_key("hip.K"), 10, r.rules());
            }).find("75 %"),
            std::string::npos);
}

// What the users feel, not the target: a change right after another one is measured from the
// ramp's value on every channel that carries the target.
TEST(ReplParams, StepsAreMeasuredFromWhatIsAppliedWhileTheRampRuns) {
  Rules r;
  ChangeRules rules = r.rules();
  rules.applied = std::array<coupling::Gains, 2>{};
  rules.applied->at(0).joint.K << 10, 0, 10, 0;  // A: ramping from 0 to the target 40
  rules.applied->at(1).joint.K << 12, 0, 12, 0;
  const std::string why =
      refusal_of([&] { plan_change(joint_k(40, 0), parse_param_key("hip.K"), 60, rules); });
  EXPECT_NE(why.find("hip.K 40 -> 60 Nm/rad is a step of 500 % of its applied value; applied on "
                     "A now: 10 Nm/rad, still ramping to 40 (let the ramp end first)"),
            std::string::npos)
      << why;
  // 15 is 50 % above A's 10 (and 25 % above B's 12).
  EXPECT_EQ(
      plan_change(joint_k(40, 0), parse_param_key("hip.K"), 15, rules).target.gains.joint.K[0], 15);
  // B follows A: only B's channel carries the gains, A's (0) does not count.
  CouplingSettings one_way = joint_k(40, 0);
  one_way.direction = Direction::BFollowsA;
  rules.applied->at(0).joint.K.setZero();
  rules.applied->at(1).joint.K << 40, 0, 40, 0;
  EXPECT_NO_THROW(plan_change(one_way, parse_param_key("hip.K"), 60, rules));
  rules.applied->at(1).joint.K << 30, 0, 30, 0;
  EXPECT_NE(refusal_of([&] {
              plan_change(one_way, parse_param_key("hip.K"), 60, rules);
            }).find("applied on B now: 30 Nm/rad"),
            std::string::npos);
  // A fault dropped the coupling (applied 0): steps are relative to the limit again.
  rules.applied = std::array<coupling::Gains, 2>{};
  EXPECT_NE(refusal_of([&] {
              plan_change(joint_k(40, 0), parse_param_key("hip.K"), 60, rules);
            }).find("a step of 60 % of the limit 100 Nm/rad"),
            std::string::npos);
}

// A change of direction turns a channel on with the whole target: the step rule holds there.
TEST(ReplParams, ADirectionThatTurnsAChannelOnKeepsTheStepRule) {
  const Rules r;
  CouplingSettings b_follows = joint_k(80, 0);
  b_follows.direction = Direction::BFollowsA;
  ChangeRules rules = r.rules();  // applied: A 0, B 80 (the ramps have ended)
  const std::string why = refusal_of([&] { plan_direction(b_follows, "a_follows_b", rules); });
  EXPECT_NE(why.find("direction b_follows_a -> a_follows_b would take left.hip.K on A from 0 to "
                     "80 Nm/rad at once, a step of 80 % of the limit 100 Nm/rad"),
            std::string::npos)
      << why;
  // Back to both channels from one way: B keeps its 80, A gets them at once as well.
  EXPECT_NE(refusal_of([&] { plan_direction(b_follows, "bidirectional", rules); }).find("on A"),
            std::string::npos);
  // Within a step of the limit, it may.
  CouplingSettings soft = joint_k(40, 0);
  soft.direction = Direction::BFollowsA;
  EXPECT_EQ(plan_direction(soft, "a_follows_b", rules).target.direction, Direction::AFollowsB);
}

TEST(ReplParams, FromZeroTheStepIsRelativeToTheLimit) {
  const Rules r;
  // 50 of the limit 100 is 50 %: allowed; 60 is 60 %.
  EXPECT_NO_THROW(plan_change(CouplingSettings{}, parse_param_key("K"), 50, r.rules()));
  const std::string why =
      refusal_of([&] { plan_change(CouplingSettings{}, parse_param_key("K"), 60, r.rules()); });
  EXPECT_NE(why.find("a step of 60 % of the limit 100 Nm/rad"), std::string::npos) << why;
  // The knee of joint_k(40, 0) is 0: 20 is 20 % of the limit.
  const ParamChange knee = plan_change(joint_k(40, 0), parse_param_key("knee.K"), 20, r.rules());
  EXPECT_EQ(knee.target.gains.joint.K, (model::Vec4() << 40, 20, 40, 20).finished());
}

TEST(ReplParams, LimitsAreTheProtocolsAndNamedSo) {
  Rules r;
  // 80 -> 110 would be a 37.5 % step: only the hardware limit refuses it.
  const std::string hw =
      refusal_of([&] { plan_change(joint_k(80, 0), parse_param_key("hip.K"), 110, r.rules()); });
  EXPECT_NE(hw.find("110 Nm/rad is above the hardware limit 100 Nm/rad"), std::string::npos) << hw;
  EXPECT_NE(hw.find("hip.K"), std::string::npos) << hw;
  // A protocol's tightened limit is named as the protocol's.
  r.effective.coupling.joint_k_max = 60;
  const std::string proto =
      refusal_of([&] { plan_change(joint_k(50, 0), parse_param_key("hip.K"), 70, r.rules()); });
  EXPECT_NE(proto.find("above the protocol's limit 60 Nm/rad"), std::string::npos) << proto;
  // A limit refuses before the step rule does (a clearer reason).
  const std::string both =
      refusal_of([&] { plan_change(joint_k(50, 0), parse_param_key("hip.K"), 400, r.rules()); });
  EXPECT_NE(both.find("above the protocol's limit"), std::string::npos) << both;
}

TEST(ReplParams, SchemaRulesOfTheValues) {
  const Rules r;
  EXPECT_NE(refusal_of([&] {
              plan_change(joint_k(40, 0), parse_param_key("hip.C"), -1, r.rules());
            }).find("negative: a damping is >= 0"),
            std::string::npos);
  EXPECT_NE(refusal_of([&] {
              plan_change(joint_k(40, 0), parse_param_key("hip.K"), std::nan(""), r.rules());
            }).find("not a finite number"),
            std::string::npos);
  EXPECT_NE(refusal_of([&] {
              plan_change(joint_k(4, 0), parse_param_key("hip.K"), -2, r.rules());
            }).find("competitive"),
            std::string::npos);  // negative stiffness needs competitive = true
  EXPECT_NE(refusal_of([&] {
              plan_change(joint_k(40, 0), parse_param_key("Kx"), 100, r.rules());
            }).find("task-space value but the coupling is in joint space"),
            std::string::npos);
  CouplingSettings asym = joint_k(40, 0);
  asym.direction = Direction::Asymmetric;
  EXPECT_NE(refusal_of([&] {
              plan_change(asym, parse_param_key("hip.K"), 45, r.rules());
            }).find("asymmetric"),
            std::string::npos);
}

TEST(ReplParams, NeutralAnglesInDegreesRampAtTheirRate) {
  const Rules r;
  // 10 deg of the 30 deg limit (33 %); 10 deg at 15 deg/s takes 0.67 s.
  const ParamChange c =
      plan_change(joint_k(40, 0), parse_param_key("hip.neutral_deg"), 10, r.rules());
  EXPECT_NEAR(c.target.gains.joint.q0[0], 10 * kDeg, 1e-12);
  EXPECT_NEAR(c.target.gains.joint.q0[2], 10 * kDeg, 1e-12);
  EXPECT_EQ(c.target.gains.joint.q0[1], 0);
  EXPECT_NEAR(c.ramp_time, 10.0 / 15.0, 1e-9);
  EXPECT_EQ(c.shown, "hip.neutral_deg 0 -> 10 deg (ramp 0.7 s)");
}

TEST(ReplParams, TheSameValueIsNoChange) {
  const Rules r;
  const ParamChange c = plan_change(joint_k(40, 0), parse_param_key("hip.K"), 40, r.rules());
  EXPECT_TRUE(c.no_change);
  EXPECT_EQ(c.shown, "hip.K is already 40 Nm/rad (nothing to change)");
}

TEST(ReplParams, DirectionChangesRampTheChannelThatGoes) {
  const Rules r;
  // B follows A: the channel on A ramps from K 40 to 0 at 50 Nm/rad per s.
  const ParamChange c = plan_direction(joint_k(40, 0), "b_follows_a", r.rules());
  EXPECT_EQ(c.target.direction, Direction::BFollowsA);
  EXPECT_DOUBLE_EQ(c.ramp_time, 0.8);
  EXPECT_EQ(c.shown, "direction bidirectional -> b_follows_a (ramp 0.8 s)");
  const std::string why =
      refusal_of([&] { plan_direction(joint_k(40, 0), "b_folows_a", r.rules()); });
  EXPECT_NE(why.find("did you mean 'b_follows_a'?"), std::string::npos) << why;
  EXPECT_NE(refusal_of([&] {
              plan_direction(CouplingSettings{}, "b_follows_a", r.rules());
            }).find("set a gain first"),
            std::string::npos);
}

TEST(ReplParams, ASpaceChangeRampsOutThenIn) {
  CouplingSettings task;
  task.space = Space::Task;
  task.gains.task.K << 100, 0;
  // Joint K 40 out (0.8 s), then task Kx 100 in at 250 N/m per s (0.4 s).
  EXPECT_DOUBLE_EQ(ramp_time(joint_k(40, 0), task), 0.8 + 0.4);
  EXPECT_DOUBLE_EQ(ramp_time(CouplingSettings{}, task), 0.4);
}

TEST(ReplParams, DescribesTheTargetInTherapistsUnits) {
  EXPECT_EQ(describe_coupling(CouplingSettings{}), "none (transparency)");
  EXPECT_EQ(describe_coupling(joint_k(40, 20)),
            "joint, bidirectional, K hip 40, knee 20 Nm/rad, C 0 Nms/rad");
}

// ---- the REPL on the engine -------------------------------------------------------------------

// The REPL over an engine-backed host on the stepped clock (no tick runs unless the test runs
// them): its session folder in a temporary directory.
struct ReplOnHost {
  test::TempDir dir;
  std::ostringstream host_out, out;
  std::unique_ptr<EngineHost> host;
  std::unique_ptr<Repl> repl;
  explicit ReplOnHost(engine::TickProbe* probe = nullptr) {
    test::enter_source_dir();
    EngineHostOptions o;
    o.clock = engine::ClockKind::kStepped;
    o.session.out_dir = dir.path() / "session";
    o.out = &host_out;
    o.probe = probe;
    host = std::make_unique<EngineHost>(load_hardware("hw/sim-dyad.lua"), std::move(o));
    host->start();
    ReplOptions ro;
    ro.out = &out;
    repl = std::make_unique<Repl>(*host, ro);
  }
  ~ReplOnHost() {
    repl.reset();
    host->finish();
  }
  double hip_k() const { return host->coupling_target().gains.joint.K[0]; }
};

// A loop of changes: from 0 each may go to half the limit (50 Nm/rad), however many there are,
// until the ramp has brought the users there; then the next half step, and so on.
TEST(ReplOnTheEngine, ALoopOfSetsCannotOutrunTheRamp) {
  ReplOnHost r;
  const char* loop = "for k = 10, 100, 5 do pcall(set, 'hip.K', k) end";
  r.repl->feed(loop);
  EXPECT_EQ(r.hip_k(), 50) << r.out.str();
  EXPECT_EQ(r.host->engine().snapshot().exo[0].coupling_k[0], 0);  // no tick ran: nothing felt
  r.host->wait_until(r.host->now() + 1.5);                         // 50 Nm/rad at 50 Nm/rad per s
  EXPECT_NEAR(r.host->engine().snapshot().exo[0].coupling_k[0], 50, 1e-9);
  r.repl->feed(loop);
  EXPECT_EQ(r.hip_k(), 75) << r.out.str();  // 50 % above the 50 the users feel
  r.repl->feed("set hip.K 100");
  EXPECT_NE(r.out.str().find("refused: hip.K 75 -> 100 Nm/rad is a step of 100 % of its applied "
                             "value; applied on A now: 50 Nm/rad, still ramping to 75"),
            std::string::npos)
      << r.out.str();
}

// User B's e-stop, pressed while `pressed` is set.
class EstopB final : public engine::TickProbe {
 public:
  void after_read(int exo, devices::X2Reading& reading) override {
    if (exo == 1 && pressed) reading.estop_pressed = true;
  }
  bool pressed = false;
};

// The buttons in `state` and in state(), and `clear` under the recovery rules: refused while the
// e-stop is pressed, applied once it is released, both logged.
TEST(ReplOnTheEngine, StateShowsTheButtonsAndClearRecoversOnceTheEstopIsReleased) {
  EstopB estop;
  ReplOnHost r(&estop);
  r.repl->feed("state");
  EXPECT_NE(r.out.str().find("dead-man held, e-stop released"), std::string::npos) << r.out.str();
  r.repl->feed("clear");
  EXPECT_NE(r.out.str().find("nothing to clear"), std::string::npos) << r.out.str();

  estop.pressed = true;
  r.host->engine().run_until(r.host->now() + 0.1);
  r.out.str("");
  r.repl->feed("state");
  EXPECT_NE(r.out.str().find("dead-man held, e-stop pressed, faults emergency_stop"),
            std::string::npos)
      << r.out.str();
  r.out.str("");
  r.repl->feed("state().B.estop .. ' ' .. state().A.estop .. ' ' .. state().faults[1]");
  EXPECT_NE(r.out.str().find("pressed released emergency_stop"), std::string::npos) << r.out.str();
  r.out.str("");
  r.repl->feed("clear");
  EXPECT_NE(r.out.str().find("refused: exo B: emergency_stop still holds"), std::string::npos)
      << r.out.str();
  EXPECT_NE(r.host->engine().snapshot().faults, 0u);

  estop.pressed = false;  // (the host's waits end at a fault: the engine's own clock here)
  r.host->engine().run_until(r.host->now() + 0.1);
  r.out.str("");
  r.repl->feed("clear");
  EXPECT_NE(r.out.str().find("faults cleared (emergency_stop)"), std::string::npos) << r.out.str();
  EXPECT_EQ(r.host->engine().snapshot().faults, 0u);
  r.out.str("");
  r.repl->feed("#state().faults");
  EXPECT_EQ(r.out.str(), "0\n");
  r.repl.reset();
  r.host->finish();
  std::ifstream file(r.dir.path() / "session" / "events.csv");
  const std::string events{std::istreambuf_iterator<char>(file), {}};
  EXPECT_NE(events.find("command clear_faults refused: exo B: emergency_stop still holds"),
            std::string::npos)
      << events;
  EXPECT_NE(events.find("faults cleared by the operator"), std::string::npos) << events;
}

// `exodyad run --repl`: the REPL and the protocol share one Lua state, so the libraries are
// read-only for both (an assignment at the prompt once broke the running protocol).
TEST(ReplOnTheEngine, TheLibrariesAreReadOnlyAtThePromptBesideAProtocol) {
  ReplOnHost r;
  Sandbox protocol(r.dir.path());
  ReplOptions ro;
  ro.out = &r.out;
  Repl beside(*r.host, protocol, ro);
  for (const char* line : {"string.format = nil", "getmetatable('').__index.format = nil",
                           "string = {}", "table.insert = print"})
    beside.feed(line);
  const std::string out = r.out.str();
  EXPECT_NE(out.find("cannot assign to 'string.format': the libraries are read-only"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("cannot assign to 'table.insert'"), std::string::npos) << out;
  EXPECT_NE(out.find("cannot assign to 'string'"), std::string::npos) << out;
  // The protocol's own chunk formats as before.
  lua_State* L = protocol.state();
  const int top = lua_gettop(L);
  protocol.load_file(r.dir.write(
      "p.lua",
      "local t = {} table.insert(t, ('%d'):format(3)) return string.format('%s %d', t[1], 4)"));
  ASSERT_EQ(lua_pcall(L, 0, 1, 0), LUA_OK) << lua_tostring(L, -1);
  EXPECT_STREQ(lua_tostring(L, -1), "3 4");
  lua_settop(L, top);
  beside.feed("('%d'):format(7)");
  EXPECT_NE(r.out.str().find("\n7\n"), std::string::npos) << r.out.str();
}

// ---- the man page ------------------------------------------------------------------------------

// exodyad(1) lists every command at the prompt and every kind of key (the REPL's --help is
// generated from the same tables; the man page is written by hand).
TEST(ReplManPage, ListsEveryCommandAndKey) {
  std::ifstream in(std::string(EXODYAD_SOURCE_DIR) + "/man/exodyad.1");
  ASSERT_TRUE(in) << "man/exodyad.1";
  std::stringstream buf;
  buf << in.rdbuf();
  const std::string man = buf.str();
  for (const ReplCommandDoc& d : repl_command_docs()) {
    const std::string usage = d.usage;
    if (usage == "LUA") continue;
    const std::string word = usage.substr(0, usage.find(' '));
    EXPECT_NE(man.find(".It Ic " + word), std::string::npos) << word;
  }
  for (const char* key : {"[left.|right.][hip.|knee.]K", "[left.|right.][hip.|knee.]C",
                          "[left.|right.][hip.|knee.]neutral_deg", "Kx", "Cy", "neutral_cm.y",
                          "b_follows_a", "-max-step", "-history", "EXODYAD_HISTORY"})
    EXPECT_NE(man.find(key), std::string::npos) << key;
}

// ---- printing values ---------------------------------------------------------------------------

std::string printed(const char* chunk) {
  Sandbox sb(".");
  lua_State* L = sb.state();
  const int base = lua_gettop(L);
  EXPECT_EQ(luaL_loadstring(L, chunk), LUA_OK);
  EXPECT_EQ(lua_pcall(L, 0, LUA_MULTRET, 0), LUA_OK);
  const std::string s = format_values(L, base + 1);
  lua_settop(L, base);
  return s;
}

TEST(ReplPrinting, ValuesAsTheInterpreterShowsThemAndTablesExpanded) {
  EXPECT_EQ(printed("return 14"), "14");
  EXPECT_EQ(printed("return 0.5, 'text', nil, true"), "0.5\ttext\tnil\ttrue");
  EXPECT_EQ(printed("return {3, 4, 5}"), "{ 3, 4, 5 }");
  EXPECT_EQ(printed("return {b = 'x', a = 1}"), "{ a = 1, b = \"x\" }");
  EXPECT_EQ(printed("return {}"), "{}");
  EXPECT_EQ(printed("local t = {} t.self = t return t"), "{ self = {...} }");
  EXPECT_EQ(printed("return {['two words'] = 2}"), "{ [\"two words\"] = 2 }");
}

// A library is a read-only proxy (the sandbox's): printed, it shows what it holds.
TEST(ReplPrinting, ALibraryShowsWhatItHolds) {
  Sandbox sb(".");
  lua_State* L = sb.state();
  const int top = lua_gettop(L);
  sb.push_globals(L);
  lua_getfield(L, -1, "math");
  const std::string s = format_values(L, lua_gettop(L));
  lua_settop(L, top);
  EXPECT_NE(s.find("pi = 3.1415926535898"), std::string::npos) << s;
  EXPECT_NE(s.find("floor = function: "), std::string::npos) << s;
}

}  // namespace
}  // namespace exodyad::script
