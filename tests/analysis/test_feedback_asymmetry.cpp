// The paper's unidirectional trial with visual feedback through the whole run path:
// hw/sim-dyad.lua, script::EngineHost on the stepped clock (what `exodyad run --fast` drives),
// the protocol language's trial{ feedback = ... } handing the scaled reference to the simulated
// user A (EngineHost::Feedback), WECC, the unidirectional coupling (B follows A, K 100 Nm/rad,
// C 10 Nm s/rad), the session log, and the report's peak-flexion metric read back from the CSVs
// (analysis::analyse_trial). An uncoupled trial without feedback first, in the same session:
// the users' own left/right difference in the simulated X2, the baseline of what the feedback
// adds.
//
// The bound, derived from the displayed path (hw/reference/normative-ankle.csv, user A's own
// pattern, scaled +35 % fore-aft and +20 % vertically about its centre): its knee angles by
// two-link inverse kinematics (X2 thigh 0.39 m, shank 0.40 m) peak at 61.4 deg against the
// unscaled path's 60.2 deg, +1.2 deg, when the path is taken as drawn, its stance part below
// the leg's reach; registered to the ground (the user's stance foot on the belt, the loop's
// lowest point at his own lowest ankle, sim/walker.hpp) the +20 % goes into foot clearance and
// the knee peaks at 63.9 deg: +3.7 deg asked. A user who follows it at least half way adds more
// than 1.85 deg to his left-minus-right knee peak; the follower, coupled at every joint, takes
// it over in the same direction. The hip is not bound: the scaled path asks the hip for its
// extra flexion only at heel strike (+5.8 deg) and for about +2 deg before it, within the
// simulated users' trial-to-trial spread of their own left/right difference (0.5..2 deg).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "analysis/metrics.hpp"
#include "analysis/session_reader.hpp"
#include "hardware/hardware.hpp"
#include "host/engine_host.hpp"
#include "script/protocol_runner.hpp"

namespace exodyad::analysis {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

std::filesystem::path fresh_dir(const std::string& name) {
  const auto dir = std::filesystem::path(EXODYAD_BINARY_DIR) / "test_output" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// Left minus right peak flexion, deg, of a user's mean cycles.
double asymmetry(const TrialMetrics& m, int user, int joint) {
  const UserMetrics& u = m.user[static_cast<std::size_t>(user)];
  return (u.peak_flexion[joint][kLeft] - u.peak_flexion[joint][kRight]) * kDeg;
}

// Vertical excursion of a user's ankle (hip-centred, from the logged ankle columns) over the
// analysed part of a trial, m.
double ankle_height_range(const TrialData& d, int user, int leg, double from) {
  double lo = 1e9, hi = -1e9;
  for (const log::TickRow& r : d.rows[static_cast<std::size_t>(user)]) {
    if (r.time < from) continue;
    const double y = leg == kLeft ? r.ankle_l_from_hip[1] : r.ankle_r_from_hip[1];
    lo = std::min(lo, y);
    hi = std::max(hi, y);
  }
  return hi - lo;
}

TEST(FeedbackAsymmetry, LeaderTracksTheScaledLegAndTheFollowerTakesItOver) {
  const auto dir = fresh_dir("feedback_asymmetry");
  const auto protocol = dir / "uni.lua";
  {
    std::ofstream f(protocol);
    // The paper's one-minute trials; user A's take-over of the display (0.2 s + 3 x 7.5 s,
    // sim::VisualReference) is discarded with the first 8 of his 2.7-s strides in the X2.
    f << "protocol{ name = 'feedback_asymmetry', discard_cycles = 8 }\n"
         "trial{ name = 'nc', duration = 60, coupling = none() }\n"
         "trial{ name = 'unidirectional', duration = 60,\n"
         "       coupling = joint{ K = 100, C = 10, direction = 'b_follows_a' },\n"
         "       feedback = { user = 'A', leg = 'left', scale = { x = 1.35, y = 1.20 } } }\n";
  }
  const script::HardwareDescription hw =
      script::load_hardware(std::filesystem::path(EXODYAD_SOURCE_DIR) / "hw/sim-dyad.lua");
  std::ostringstream out;
  {
    script::EngineHostOptions o;
    o.clock = engine::ClockKind::kStepped;
    o.session.out_dir = dir / "session";
    o.session.info.protocol_name = "feedback_asymmetry";
    o.session.info.protocol_path = protocol.string();
    o.out = &out;
    script::EngineHost host(hw, std::move(o));
    const script::RunResult r = script::run_protocol(protocol, host);
    ASSERT_EQ(r.status, script::RunStatus::Completed) << r.error << "\n" << out.str();
    ASSERT_TRUE(host.finish());
  }

  const Session session = load_session(dir / "session");
  ASSERT_EQ(session.file.trials.size(), 2u);
  AnalysisOptions options;
  options.discard_cycles = 8;
  const TrialData nc_data = load_trial(session, session.file.trials[0]);
  const TrialData uni_data = load_trial(session, session.file.trials[1]);
  ASSERT_EQ(nc_data.error, "");
  ASSERT_EQ(uni_data.error, "");
  const TrialMetrics nc = analyse_trial(nc_data, options);
  const TrialMetrics uni = analyse_trial(uni_data, options);
  for (const TrialMetrics* m : {&nc, &uni})
    for (int u = 0; u < 2; ++u)
      for (int l = 0; l < 2; ++l) ASSERT_GE(m->user[u].cycles[l], 8) << m->name;

  const double a_knee = asymmetry(uni, 0, kKnee) - asymmetry(nc, 0, kKnee);
  const double b_knee = asymmetry(uni, 1, kKnee) - asymmetry(nc, 1, kKnee);
  std::printf(
      "peak flexion L-R, deg: baseline A hip %.1f knee %.1f, B hip %.1f knee %.1f; "
      "unidirectional with feedback A hip %.1f knee %.1f, B hip %.1f knee %.1f\n",
      asymmetry(nc, 0, kHip), asymmetry(nc, 0, kKnee), asymmetry(nc, 1, kHip),
      asymmetry(nc, 1, kKnee), asymmetry(uni, 0, kHip), asymmetry(uni, 0, kKnee),
      asymmetry(uni, 1, kHip), asymmetry(uni, 1, kKnee));
  // The leader: the scaled (left) leg flexes more, by at least half of what the path asks.
  constexpr double kAsked = 3.7;  // deg, knee peak of the ground-registered path (above)
  EXPECT_GT(asymmetry(uni, 0, kKnee), 0.0);
  EXPECT_GT(a_knee, 0.5 * kAsked);
  // The follower, who sees nothing: the same way round, through the coupling alone.
  EXPECT_GT(asymmetry(uni, 1, kKnee), 0.0);
  EXPECT_GT(b_knee, 0.5 * kAsked);

  // A's left ankle rises higher in swing, toward the displayed +20 %; his right ankle does not.
  const double from = uni_data.rows[0].front().time + 25.0;
  const double from_nc = nc_data.rows[0].front().time + 25.0;
  const double left =
      ankle_height_range(uni_data, 0, kLeft, from) / ankle_height_range(nc_data, 0, kLeft, from_nc);
  const double right = ankle_height_range(uni_data, 0, kRight, from) /
                       ankle_height_range(nc_data, 0, kRight, from_nc);
  std::printf("A's ankle height excursion, feedback / baseline: left %.2f, right %.2f\n", left,
              right);
  EXPECT_GT(left, 1.10);
  EXPECT_NEAR(right, 1.0, 0.05);
}

}  // namespace
}  // namespace exodyad::analysis
