// What the per-call functions refuse, in every build type: a workspace that does not serve the
// model it is given with, and a support a function has no chain for. They run in the real-time
// tick, so a refusal is NaN outputs and `false`, never an exception.
#include <gtest/gtest.h>

#include <cmath>
#include <utility>

#include "model/model.hpp"
#include "model_fixture.hpp"

namespace exodyad::model {
namespace {

using testing::x2_urdf;

bool all_nan(const PointKinematics& k) {
  return k.r.array().isNaN().all() && k.rd.array().isNaN().all() && k.J.array().isNaN().all() &&
         k.Jdot_qd.array().isNaN().all();
}
bool all_nan(const Dynamics& d) {
  return d.M.array().isNaN().all() && d.Cqd.array().isNaN().all() && d.g.array().isNaN().all();
}
bool all_nan(const JointPositions& j) {
  for (const Vec2* p : {&j.hip, &j.knee_L, &j.knee_R, &j.ankle_L, &j.ankle_R, &j.backpack_top})
    if (!p->array().isNaN().all()) return false;
  return true;
}

class RefusalTest : public ::testing::Test {
 protected:
  std::unique_ptr<const ExoModel> model = ExoModel::load(x2_urdf());
  const Vec5 q{0.1, 0.4, 0.3, -0.2, 0.6}, qd{0.2, -1, 1.5, 0.8, -0.4};

  // Every function with `data` given for `model`; true when all of them refused.
  static bool all_refused(const ExoModel& m, ModelData& data, const Vec5& q, const Vec5& qd) {
    PointKinematics k;
    Dynamics d;
    JointPositions j;
    bool refused = true;
    for (const Support s : testing::kAllSupports) {
      refused = !compute_dynamics(m, data, s, q, qd, d) && all_nan(d) && refused;
      refused = !joint_positions(m, data, s, q, j) && all_nan(j) && refused;
      refused = std::isnan(potential_energy(m, data, s, q)) && refused;
    }
    for (const double alpha : {0.0, 0.4, 1.0})
      refused = !compute_blended_dynamics(m, data, alpha, q, qd, d) && all_nan(d) && refused;
    for (const Support s : {Support::LeftStance, Support::RightStance})
      refused = !swing_ankle(m, data, s, q, qd, k) && all_nan(k) && refused;
    for (const Leg leg : {Leg::Left, Leg::Right})
      refused = !ankle_from_hip(m, data, leg, q, qd, k) && all_nan(k) && refused;
    return refused;
  }
};

// Two devices of a dyad have two models (the simulator: plant and controller model); their
// workspaces must not be swapped. Without the check, the other model's chains answered: another
// shank length, other masses, and no sign of it.
TEST_F(RefusalTest, WorkspaceOfAnotherModel) {
  ModelParameters shorter;
  shorter.shank_length = 0.30;
  const auto other = ExoModel::load(x2_urdf(), shorter);
  ModelData other_data(*other);
  EXPECT_TRUE(all_refused(*model, other_data, q, qd));

  // The same workspace with its own model computes.
  PointKinematics k;
  EXPECT_TRUE(swing_ankle(*other, other_data, Support::LeftStance, q, qd, k));
  EXPECT_TRUE(k.r.allFinite());
  Dynamics d;
  EXPECT_TRUE(compute_blended_dynamics(*other, other_data, 0.4, q, qd, d));
  EXPECT_TRUE(d.M.allFinite());
}

// Even a model loaded from the same file is another model (another set of chains).
TEST_F(RefusalTest, WorkspaceOfAnIdenticalModel) {
  const auto twin = ExoModel::load(x2_urdf());
  ModelData twin_data(*twin);
  EXPECT_TRUE(all_refused(*model, twin_data, q, qd));
}

TEST_F(RefusalTest, MovedFromWorkspace) {
  ModelData data(*model);
  ModelData moved(std::move(data));
  EXPECT_TRUE(all_refused(*model, data, q, qd));
  PointKinematics k;
  EXPECT_TRUE(ankle_from_hip(*model, moved, Leg::Right, q, qd, k));
  EXPECT_TRUE(k.r.allFinite());
}

TEST_F(RefusalTest, SwingAnkleNeedsASingleStance) {
  ModelData data(*model);
  PointKinematics k;
  EXPECT_FALSE(swing_ankle(*model, data, Support::Hanging, q, qd, k));
  EXPECT_TRUE(all_nan(k));
}

}  // namespace
}  // namespace exodyad::model
