// Per-device parameters over the URDF: lengths and inertias replace the URDF's, payloads add
// rigid bodies, rotor inertia stays out of M. Expected values: the planar reference built with
// the same numbers, payloads as separate bodies (no parallel-axis arithmetic shared with src/).
#include <gtest/gtest.h>

#include <cmath>

#include "model/model.hpp"
#include "model_fixture.hpp"
#include "planar_reference.hpp"

namespace exodyad::model {
namespace {

using testing::kAllSupports;
using testing::RandomStates;
using testing::x2_urdf;

double max_abs(const Eigen::MatrixXd& m) { return m.cwiseAbs().maxCoeff(); }

Dynamics dynamics(const ExoModel& model, Support s, const Vec5& q, const Vec5& qd) {
  ModelData data(model);
  Dynamics d;
  compute_dynamics(model, data, s, q, qd, d);
  return d;
}

TEST(Parameters, DefaultsAreTheUrdfValues) {
  const auto model = ExoModel::load(x2_urdf());
  EXPECT_DOUBLE_EQ(model->thigh_length(), 0.39);
  EXPECT_DOUBLE_EQ(model->shank_length(), 0.40);
  EXPECT_DOUBLE_EQ(model->backpack_height(), 0.55);
  EXPECT_NEAR(model->total_mass(), 10.3 + 2 * (2.84 + 2.36), 1e-12);  // CORC's masses, lumped
  const SegmentInertia& b = model->body(Body::Backpack);
  EXPECT_DOUBLE_EQ(b.com_along, 0.25);
  EXPECT_DOUBLE_EQ(b.com_normal, -0.10);  // behind the trunk line
  EXPECT_DOUBLE_EQ(model->body(Body::RightShank).com_along, 0.352);
  EXPECT_EQ(model->rotor_inertia(), Vec4::Zero());
}

TEST(Parameters, ShorterShankChangesResultsAsTheClosedFormSays) {
  ModelParameters params;
  params.shank_length = 0.37;
  const auto model = ExoModel::load(x2_urdf(), params);
  const auto standard = ExoModel::load(x2_urdf());
  EXPECT_DOUBLE_EQ(model->shank_length(), 0.37);
  ModelData data(*model);
  PointKinematics k;
  ankle_from_hip(*model, data, Leg::Left, Vec5::Zero(), Vec5::Zero(), k);
  EXPECT_LT((k.r - Vec2(0, -(0.39 + 0.37))).norm(), 1e-12);

  reference::Params p;
  p.shank_length = 0.37;
  RandomStates states(19);
  for (const Support s : kAllSupports) {
    const auto ref = reference::make(s, p);
    const auto ref_standard = reference::make(s);
    for (int n = 0; n < 3; ++n) {
      const Vec5 q = states.q(), qd = states.qd();
      const Dynamics d = dynamics(*model, s, q, qd);
      EXPECT_TRUE(testing::matches(d, ref, q, qd, 1e-10)) << to_string(s);
      // ... and the change from the standard model is the closed form's change.
      const Dynamics d0 = dynamics(*standard, s, q, qd);
      EXPECT_LT(max_abs((d.M - d0.M) - (ref.M(q) - ref_standard.M(q))), 1e-10);
      if (s != Support::Hanging) {
        EXPECT_GT(max_abs(d.M - d0.M), 1e-3) << to_string(s);
      }
    }
  }
  // Hanging, the shank length only moves the ankle: the shank COM is measured from the knee.
  const Vec5 q(0.1, 0.5, 0.4, -0.2, 0.9);
  EXPECT_LT(max_abs(dynamics(*model, Support::Hanging, q, Vec5::Zero()).M -
                    dynamics(*standard, Support::Hanging, q, Vec5::Zero()).M),
            1e-12);
}

TEST(Parameters, InertiaOverridesReplaceTheUrdf) {
  ModelParameters params;
  params.thigh_length = 0.37;
  params.thigh = SegmentInertia{3.1, 0.25, 0.01, 0.05};
  params.backpack = SegmentInertia{12.0, 0.3, -0.05, 0.3};
  const auto model = ExoModel::load(x2_urdf(), params);
  EXPECT_NEAR(model->total_mass(), 12.0 + 2 * (3.1 + 2.36), 1e-12);
  reference::Params p;
  p.thigh_length = 0.37;
  p.thigh = *params.thigh;
  p.backpack = *params.backpack;
  RandomStates states(23);
  for (const Support s : kAllSupports) {
    const auto ref = reference::make(s, p);
    const Vec5 q = states.q(), qd = states.qd();
    EXPECT_TRUE(testing::matches(dynamics(*model, s, q, qd), ref, q, qd, 1e-10)) << to_string(s);
  }
}

// The user's body segments (Winter's anthropometrics for a 70 kg, 1.6 m person, roughly) added
// to the exo's, as the simulator does.
TEST(Parameters, PayloadsAddRigidBodies) {
  ModelParameters params;
  params.backpack_payload = SegmentInertia{35.0, 0.30, 0.02, 1.5};
  params.thigh_payload = SegmentInertia{7.0, 0.17, 0.02, 0.10};
  params.shank_payload = SegmentInertia{3.3, 0.17, -0.01, 0.04};
  const auto model = ExoModel::load(x2_urdf(), params);
  EXPECT_NEAR(model->total_mass(), 20.7 + 35.0 + 2 * (7.0 + 3.3), 1e-12);
  RandomStates states(29);
  for (const Support s : kAllSupports) {
    auto ref = reference::make(s);
    // Each payload as its own body, fixed to its segment (same angle, offset from the joint).
    const auto add = [&ref](int host, const reference::Point& joint, const SegmentInertia& pl,
                            double along_sign) {
      const Vec5 w = ref.bodies[host].w;
      ref.bodies.push_back({pl.mass, pl.inertia_com, w,
                            joint.plus(w, Vec2(pl.com_normal, along_sign * pl.com_along))});
    };
    const auto hip = ref.hip, knee_l = ref.knee_L, knee_r = ref.knee_R;
    add(0, hip, params.backpack_payload, 1);
    add(1, hip, params.thigh_payload, -1);
    add(2, knee_l, params.shank_payload, -1);
    add(3, hip, params.thigh_payload, -1);
    add(4, knee_r, params.shank_payload, -1);
    for (int n = 0; n < 3; ++n) {
      const Vec5 q = states.q(), qd = states.qd();
      EXPECT_TRUE(testing::matches(dynamics(*model, s, q, qd), ref, q, qd, 1e-9)) << to_string(s);
    }
  }
}

TEST(Parameters, RotorInertiaIsKeptOutOfTheMassMatrix) {
  ModelParameters params;
  params.rotor_inertia << 1.9, 1.9, 1.8, 2.0;  // about CORC's 1.9 kg m^2 per joint
  const auto model = ExoModel::load(x2_urdf(), params);
  const auto standard = ExoModel::load(x2_urdf());
  EXPECT_EQ(model->rotor_inertia(), params.rotor_inertia);
  const Vec5 q(0.1, 0.5, 0.4, -0.2, 0.9);
  for (const Support s : kAllSupports)
    EXPECT_EQ(dynamics(*model, s, q, Vec5::Zero()).M, dynamics(*standard, s, q, Vec5::Zero()).M);
}

}  // namespace
}  // namespace exodyad::model
