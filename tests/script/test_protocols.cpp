// protocols/ on the VirtualHost: every file runs to completion with the paper's conditions, and
// the scheduler's behaviour (callbacks, early stop, cancellation, prompts, wait_cycles, state()).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "script/coupling_spec.hpp"
#include "script/protocol_runner.hpp"
#include "script/virtual_host.hpp"
#include "script_test_support.hpp"

namespace exodyad::script {
namespace {

namespace fs = std::filesystem;
using coupling::Direction;
using coupling::Space;
using Kind = VirtualHost::Call::Kind;
using test::TempDir;

constexpr double kDeg = std::numbers::pi / 180.0;

class Protocols : public ::testing::Test {
 protected:
  void SetUp() override { test::enter_source_dir(); }

  // Runs a protocol of protocols/ with every prompt answered.
  RunResult run(const std::string& file, VirtualHost& host) {
    RunOptions o;
    o.prompts = PromptMode::AssumeYes;
    return run_protocol(file, host, o);
  }
  // The single trial a condition file begins.
  TrialSpec condition(const std::string& file) {
    VirtualHost host;
    const RunResult r = run("protocols/conditions/" + file, host);
    EXPECT_EQ(r.status, RunStatus::Completed) << r.error;
    EXPECT_EQ(host.count(Kind::BeginTrial), 1);
    EXPECT_EQ(host.count(Kind::EndTrial), 1);
    for (const auto& c : host.calls())
      if (c.kind == Kind::BeginTrial) return *c.trial;
    return {};
  }
};

Vec4 all(double v) { return Vec4::Constant(v); }

TEST_F(Protocols, EveryFileRunsToCompletion) {
  int files = 0;
  for (const auto& e : fs::recursive_directory_iterator("protocols")) {
    if (e.path().extension() != ".lua") continue;
    ++files;
    VirtualHost host;
    const RunResult r = run(e.path().string(), host);
    EXPECT_EQ(r.status, RunStatus::Completed) << e.path() << ": " << r.error;
    EXPECT_EQ(host.count(Kind::BeginTrial), host.count(Kind::EndTrial)) << e.path();
    EXPECT_GE(host.count(Kind::BeginTrial), 1) << e.path();
    for (const auto& c : host.calls()) {
      if (c.kind == Kind::EndTrial) {
        EXPECT_EQ(c.end, TrialEnd::Completed) << e.path();
      }
    }
  }
  EXPECT_EQ(files, 8);  // seven conditions and the session
}

TEST_F(Protocols, NoConnection) {
  const TrialSpec t = condition("no_connection.lua");
  EXPECT_EQ(t.name, "nc");
  EXPECT_DOUBLE_EQ(t.duration, 60);
  EXPECT_EQ(t.coupling.space, Space::None);
  EXPECT_EQ(t.discard_cycles, 2);
  EXPECT_FALSE(t.feedback);
  EXPECT_EQ(t.coupling_summary, "none (transparency)");
}

TEST_F(Protocols, SoftAndHard) {
  const TrialSpec soft = condition("soft.lua");
  EXPECT_EQ(soft.coupling.space, Space::Joint);
  EXPECT_EQ(soft.coupling.direction, Direction::Bidirectional);
  EXPECT_EQ(soft.coupling.gains.joint.K, all(30));
  EXPECT_EQ(soft.coupling.gains.joint.C, all(4));
  EXPECT_EQ(soft.coupling.gains.joint.q0, all(0));
  EXPECT_EQ(soft.coupling_summary, "joint, bidirectional, K 30 Nm/rad, C 4 Nms/rad");
  const TrialSpec hard = condition("hard.lua");
  EXPECT_EQ(hard.coupling.gains.joint.K, all(70));
  EXPECT_EQ(hard.coupling.gains.joint.C, all(10));
  EXPECT_DOUBLE_EQ(hard.duration, 60);
}

TEST_F(Protocols, NeutralAnglesAtHipAndKnee) {
  const TrialSpec hip = condition("hard_hip_neutral.lua");
  EXPECT_EQ(hip.coupling.gains.joint.K, all(70));
  const Vec4 q0_hip = (Vec4() << 30 * kDeg, 0, 30 * kDeg, 0).finished();  // [hip_L, knee_L, ...]
  EXPECT_TRUE(hip.coupling.gains.joint.q0.isApprox(q0_hip));
  const TrialSpec knee = condition("hard_knee_neutral.lua");
  const Vec4 q0_knee = (Vec4() << 0, 20 * kDeg, 0, 20 * kDeg).finished();
  EXPECT_TRUE(knee.coupling.gains.joint.q0.isApprox(q0_knee));
  EXPECT_EQ(knee.coupling_summary,
            "joint, bidirectional, K 70 Nm/rad, C 10 Nms/rad, neutral hip 0, knee 20 deg");
}

TEST_F(Protocols, UnidirectionalWithVisualFeedbackForA) {
  const TrialSpec t = condition("unidirectional_feedback.lua");
  EXPECT_EQ(t.coupling.direction, Direction::BFollowsA);  // only B feels the coupling
  EXPECT_EQ(t.coupling.gains.joint.K, all(100));
  EXPECT_EQ(t.coupling.gains.joint.C, all(10));
  ASSERT_TRUE(t.feedback);
  EXPECT_EQ(t.feedback->user, User::A);
  EXPECT_EQ(t.feedback->leg, model::Leg::Left);
  EXPECT_DOUBLE_EQ(t.feedback->scale[0], 1.35);  // +35 % horizontally
  EXPECT_DOUBLE_EQ(t.feedback->scale[1], 1.20);  // +20 % vertically
}

TEST_F(Protocols, TaskSpaceUnidirectional) {
  const TrialSpec t = condition("task_unidirectional.lua");
  EXPECT_EQ(t.coupling.space, Space::Task);
  EXPECT_EQ(t.coupling.direction, Direction::BFollowsA);
  EXPECT_EQ(t.coupling.gains.task.K, model::Vec2(0, 250));  // vertical only
  EXPECT_EQ(t.coupling.gains.task.C, model::Vec2(0, 50));
  EXPECT_EQ(t.discard_cycles, 0);  // standing, no gait cycles
}

TEST_F(Protocols, TheWholeSessionInThePapersOrder) {
  VirtualHost host;  // stride 2.4 s
  const RunResult r = run("protocols/icorr2023.lua", host);
  ASSERT_EQ(r.status, RunStatus::Completed) << r.error;
  const std::vector<std::string> order = {
      "nc", "soft", "hard", "hard_hip30", "hard_knee20", "unidirectional", "task_unidirectional"};
  ASSERT_EQ(r.timeline.trials.size(), order.size());
  for (std::size_t i = 0; i < order.size(); ++i) {
    EXPECT_EQ(r.timeline.trials[i].name, order[i]);
    EXPECT_EQ(r.timeline.trials[i].index, static_cast<int>(i) + 1);
    EXPECT_DOUBLE_EQ(r.timeline.trials[i].duration, 60);
  }
  EXPECT_EQ(r.timeline.protocol.name, "icorr2023");
  int prompts = 0, rests = 0;
  double previous_end = 0;
  for (const auto& e : r.timeline.entries) {
    EXPECT_GE(e.start, previous_end - 1e-9);  // in order, no overlap
    previous_end = e.start + e.duration;
    if (e.kind == TimelineEntry::Kind::Prompt) ++prompts;
    if (e.kind == TimelineEntry::Kind::Rest) {
      ++rests;
      EXPECT_DOUBLE_EQ(e.duration, 60);
    }
    if (e.kind == TimelineEntry::Kind::WaitCycles) {
      // Two heel strikes of A, 2.4 s apart: 2.4 < wait <= 4.8 s (+ one poll period).
      EXPECT_GT(e.duration, 2.4);
      EXPECT_LE(e.duration, 4.8 + 0.011);
    }
  }
  EXPECT_EQ(prompts, 7);
  EXPECT_EQ(rests, 6);
  // Every block starts on a heel strike (multiples of 2.4 s), so each wait is a full 4.8 s:
  // 6 x (4.8 + 60) walking + 6 x 60 rests + 60 task = 808.8 s.
  EXPECT_NEAR(r.timeline.end, 808.8, 0.05);
  // The host saw each trial begin and end, and the protocol before anything else.
  ASSERT_FALSE(host.calls().empty());
  EXPECT_EQ(host.calls().front().kind, Kind::BeginProtocol);
  EXPECT_EQ(host.count(Kind::BeginTrial), 7);
  EXPECT_EQ(host.count(Kind::Mark), 1);
}

TEST_F(Protocols, RunsAreDeterministic) {
  VirtualHost a, b;
  const RunResult x = run("protocols/icorr2023.lua", a), y = run("protocols/icorr2023.lua", b);
  ASSERT_EQ(x.timeline.entries.size(), y.timeline.entries.size());
  for (std::size_t i = 0; i < x.timeline.entries.size(); ++i) {
    EXPECT_EQ(x.timeline.entries[i].start, y.timeline.entries[i].start);
    EXPECT_EQ(x.timeline.entries[i].duration, y.timeline.entries[i].duration);
  }
}

// ---- scheduler behaviour, on small protocols in a temporary folder ----------------------------

RunResult run_text(const std::string& text, VirtualHost& host,
                   PromptMode prompts = PromptMode::AssumeYes,
                   std::vector<std::string>* printed = nullptr) {
  TempDir dir;
  const fs::path file = dir.write("p.lua", text);
  RunOptions o;
  o.prompts = prompts;
  o.sandbox.print = [printed](std::string_view s) {
    if (printed) printed->emplace_back(s);
  };
  return run_protocol(file, host, o);
}

TEST(Scheduler, EachIsCalledEveryPeriodOnTheVirtualClock) {
  VirtualHost host;
  std::vector<std::string> printed;
  const RunResult r = run_text(
      "trial{ name = 't', duration = 10, every = 2.5,\n"
      "       each = function(s) print(s.time, s.trial, s.trial_time) end }\n",
      host, PromptMode::AssumeYes, &printed);
  ASSERT_EQ(r.status, RunStatus::Completed) << r.error;
  // 2.5, 5, 7.5 (not at the end, 10).
  EXPECT_EQ(printed, (std::vector<std::string>{"2.5\tt\t2.5", "5.0\tt\t5.0", "7.5\tt\t7.5"}));
  EXPECT_DOUBLE_EQ(r.timeline.end, 10);
}

TEST(Scheduler, EachReturningFalseEndsTheTrialEarly) {
  VirtualHost host;
  const RunResult r = run_text(
      "local result = trial{ name = 't', duration = 60, each = function(s)\n"
      "  return s.trial_time < 3 end }\n"
      "mark(result)\n",
      host);
  ASSERT_EQ(r.status, RunStatus::Completed) << r.error;
  EXPECT_EQ(r.timeline.entries.at(0).end, TrialEnd::Stopped);
  EXPECT_DOUBLE_EQ(r.timeline.entries.at(0).duration, 3);  // callbacks at 1, 2, 3: false at 3
  EXPECT_EQ(host.calls().back().text, "stopped");
}

TEST(Scheduler, CancellationEndsTheTrialAndTheRun) {
  VirtualHost::Options o;
  o.cancel_at = 30;
  VirtualHost host(o);
  const RunResult r = run_text(
      "trial{ name = 'a', duration = 60, coupling = joint{ K = 30 } }\n"
      "trial{ name = 'b', duration = 60 }\n",
      host);
  EXPECT_EQ(r.status, RunStatus::Cancelled);
  EXPECT_EQ(host.count(Kind::BeginTrial), 1);  // b never began
  ASSERT_EQ(host.count(Kind::EndTrial), 1);
  for (const auto& c : host.calls()) {
    if (c.kind != Kind::EndTrial) continue;
    EXPECT_EQ(c.end, TrialEnd::Cancelled);
    EXPECT_DOUBLE_EQ(c.time, 30);
  }
}

TEST(Scheduler, InteractivePromptsReturnTheAnswerAndAnAbortCancels) {
  VirtualHost::Options o;
  o.answers = {"ready", "go"};
  VirtualHost host(o);
  const RunResult r =
      run_text("mark(prompt('one?') .. '+' .. prompt('two?'))\n", host, PromptMode::Ask);
  ASSERT_EQ(r.status, RunStatus::Completed) << r.error;
  EXPECT_EQ(host.calls().back().text, "ready+go");
  EXPECT_TRUE(host.calls().at(1).asked);

  VirtualHost::Options ao;
  ao.operator_aborts = true;
  VirtualHost aborting(ao);
  const RunResult c =
      run_text("prompt('start?')\ntrial{ name = 'x', duration = 5 }\n", aborting, PromptMode::Ask);
  EXPECT_EQ(c.status, RunStatus::Cancelled);
  EXPECT_EQ(aborting.count(Kind::BeginTrial), 0);

  VirtualHost yes;
  const RunResult y = run_text("mark('[' .. prompt('one?') .. ']')\n", yes, PromptMode::AssumeYes);
  ASSERT_EQ(y.status, RunStatus::Completed) << y.error;
  EXPECT_FALSE(yes.calls().at(1).asked);  // logged, answered automatically
  EXPECT_EQ(yes.calls().back().text, "[]");
}

TEST(Scheduler, WaitCyclesTimesOutWhenAIsNotWalking) {
  VirtualHost::Options o;
  o.stride_time = 0;  // nobody walks
  VirtualHost host(o);
  const RunResult r = run_text("rest(1)\nwait_cycles(2, 5)\n", host);
  EXPECT_EQ(r.status, RunStatus::Error);
  EXPECT_NE(r.error.find("p.lua:2: wait_cycles(2): only 0 heel strikes of user A in 5 s (is user "
                         "A walking?)"),
            std::string::npos)
      << r.error;
}

TEST(Scheduler, ProtocolLimitsReachTheHostConvertedToSi) {
  VirtualHost host;
  const RunResult r = run_text(
      "protocol{ name = 'careful', limits = { velocity = { hip = 90 }, rom = { knee = { max = 80 } "
      "}, coupling = { joint_K_max = 60 } } }\n"
      "trial{ name = 'x', duration = 1, coupling = joint{ K = 60 } }\n",
      host);
  ASSERT_EQ(r.status, RunStatus::Completed) << r.error;
  const SafetyLimits& l = host.applied_limits();
  EXPECT_DOUBLE_EQ(l.velocity[0], 90 * kDeg);
  EXPECT_DOUBLE_EQ(l.velocity[2], 90 * kDeg);
  EXPECT_DOUBLE_EQ(l.velocity[1], SafetyLimits{}.velocity[1]);
  EXPECT_DOUBLE_EQ(l.position_max[3], 80 * kDeg);
  EXPECT_DOUBLE_EQ(l.coupling.joint_k_max, 60);
  EXPECT_EQ(host.calls().front().kind, Kind::BeginProtocol);
  EXPECT_EQ(host.calls().front().text, "careful");
}

TEST(Scheduler, PerLegAndPerJointValuesOverrideTheGeneralOnes) {
  VirtualHost host;
  const RunResult r = run_text(
      "trial{ name = 'x', duration = 1, coupling = joint{ K = 20, C = 2, hip = { K = 40 },\n"
      "  left = { C = 3, knee = { K = 10 } } } }\n",
      host);
  ASSERT_EQ(r.status, RunStatus::Completed) << r.error;
  const auto& g = r.timeline.trials.at(0).coupling.gains.joint;
  EXPECT_EQ(g.K, (Vec4() << 40, 10, 40, 20).finished());  // [hip_L, knee_L, hip_R, knee_R]
  EXPECT_EQ(g.C, (Vec4() << 3, 3, 2, 2).finished());
  EXPECT_EQ(r.timeline.trials[0].coupling_summary,
            "joint, bidirectional, K left hip 40, left knee 10, right hip 40, right knee 20 "
            "Nm/rad, C left hip 3, left knee 3, right hip 2, right knee 2 Nms/rad");
}

TEST(Scheduler, AsymmetricAndCompetitiveCouplings) {
  VirtualHost host;
  const RunResult r = run_text(
      "trial{ name = 'x', duration = 1, coupling = asymmetric{ on_a = joint{ K = 50, C = 5 },\n"
      "  on_b = joint{ K = 20, C = 2 } } }\n"
      "trial{ name = 'y', duration = 1, coupling = joint{ K = -20, C = 2, competitive = true } }\n",
      host);
  ASSERT_EQ(r.status, RunStatus::Completed) << r.error;
  const auto& a = r.timeline.trials.at(0).coupling;
  EXPECT_EQ(a.direction, Direction::Asymmetric);
  EXPECT_EQ(a.gains.joint.K, all(50));
  EXPECT_EQ(a.gains_b.joint.K, all(20));
  const auto& c = r.timeline.trials.at(1).coupling;
  EXPECT_TRUE(c.competitive_enabled);
  EXPECT_EQ(c.gains.joint.K, all(-20));
}

TEST(Scheduler, StateShowsTheLiveStateInTherapistsUnits) {
  VirtualHost host;
  host.base_state.a.q = (Vec4() << 30 * kDeg, 60 * kDeg, -10 * kDeg, 5 * kDeg).finished();
  host.base_state.a.gait.contact = model::Contact::LeftStance;
  host.base_state.a.gait.stance_factor = 0.8;
  host.base_state.b.tau_int_rms = all(2.5);
  std::vector<std::string> printed;
  const RunResult r = run_text(
      "local s = state()\n"
      "print(s.A.angles_deg.hip_left, s.A.angles_deg.knee_left, s.A.angles_deg.hip_right,\n"
      "      s.A.contact, s.A.stance_factor, s.B.interaction_rms.knee_right, s.trial)\n"
      "trial{ name = 'soft', duration = 5, coupling = joint{ K = 30, C = 4, hip = { neutral_deg = "
      "10 } }, each = function(st)\n"
      "  print(st.trial, st.B.coupling.K.hip_left, st.B.coupling.neutral_deg.hip_right,\n"
      "        st.A.heel_strikes) return false end }\n",
      host, PromptMode::AssumeYes, &printed);
  ASSERT_EQ(r.status, RunStatus::Completed) << r.error;
  ASSERT_EQ(printed.size(), 2u);
  // Degrees from radians (rounding of 30 * pi/180 * 180/pi may leave a last-digit residue).
  EXPECT_EQ(printed[0].substr(0, 2), "30");
  EXPECT_NE(printed[0].find("\tleft_stance\t0.8\t2.5\tnil"), std::string::npos) << printed[0];
  EXPECT_EQ(printed[1].substr(0, 8), "soft\t30.");  // K 30 (a float) on B's channel
  EXPECT_NE(printed[1].find("\t10"), std::string::npos) << printed[1];
}

TEST(Scheduler, StateKeysAreTheDocumentedOnes) {
  VirtualHost host;
  std::vector<std::string> printed;
  const RunResult r = run_text(
      "local keys = {}\n"
      "local function walk(t, prefix)\n"
      "  for k, v in pairs(t) do\n"
      "    local p = prefix .. k\n"
      "    if type(v) == 'table' then walk(v, p .. '.') else keys[#keys + 1] = p end\n"
      "  end\n"
      "end\n"
      "trial{ name = 'x', duration = 2, each = function(s) walk(s, '') return false end }\n"
      "table.sort(keys)\n"
      "print(table.concat(keys, ' '))\n",
      host, PromptMode::AssumeYes, &printed);
  ASSERT_EQ(r.status, RunStatus::Completed) << r.error;
  std::string expected =
      "A.angles_deg.hip_left A.angles_deg.hip_right A.angles_deg.knee_left "
      "A.angles_deg.knee_right A.contact A.coupling.C.hip_left "
      "A.coupling.C.hip_right A.coupling.C.knee_left A.coupling.C.knee_right "
      "A.coupling.Cx A.coupling.Cy A.coupling.K.hip_left "
      "A.coupling.K.hip_right A.coupling.K.knee_left A.coupling.K.knee_right "
      "A.coupling.Kx A.coupling.Ky A.coupling.neutral_cm.x "
      "A.coupling.neutral_cm.y A.coupling.neutral_deg.hip_left "
      "A.coupling.neutral_deg.hip_right A.coupling.neutral_deg.knee_left "
      "A.coupling.neutral_deg.knee_right A.dead_man A.estop A.heel_strikes "
      "A.interaction_rms.hip_left A.interaction_rms.hip_right "
      "A.interaction_rms.knee_left A.interaction_rms.knee_right "
      "A.stance_factor";
  std::string b = expected;
  for (std::size_t p = b.find("A."); p != std::string::npos; p = b.find("A.", p + 2)) b[p] = 'B';
  expected += " " + b + " time trial trial_time";
  ASSERT_EQ(printed.size(), 1u);
  EXPECT_EQ(printed[0], expected);
}

}  // namespace
}  // namespace exodyad::script
