// Ankle kinematics and joint positions: hand-computed postures, the independent planar reference,
// and finite differences of the model's own r(q) and J(q).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "model/model.hpp"
#include "model_fixture.hpp"
#include "planar_reference.hpp"

namespace exodyad::model {
namespace {

using testing::RandomStates;
using testing::x2_urdf;

constexpr double kDeg = std::numbers::pi / 180;
constexpr double kLeg = 0.39 + 0.40;  // hw/x2.urdf's thigh + shank

class KinematicsTest : public ::testing::Test {
 protected:
  std::unique_ptr<const ExoModel> model = ExoModel::load(x2_urdf());
  ModelData data{*model};

  PointKinematics swing(Support s, const Vec5& q, const Vec5& qd = Vec5::Zero()) {
    PointKinematics k;
    swing_ankle(*model, data, s, q, qd, k);
    return k;
  }
  PointKinematics from_hip(Leg leg, const Vec5& q, const Vec5& qd = Vec5::Zero()) {
    PointKinematics k;
    ankle_from_hip(*model, data, leg, q, qd, k);
    return k;
  }
  JointPositions joints(Support s, const Vec5& q) {
    JointPositions j;
    joint_positions(*model, data, s, q, j);
    return j;
  }
  // The point a test examines, as a function of q (for the finite differences).
  PointKinematics point(int which, const Vec5& q, const Vec5& qd) {
    switch (which) {
      case 0:
        return swing(Support::LeftStance, q, qd);
      case 1:
        return swing(Support::RightStance, q, qd);
      case 2:
        return from_hip(Leg::Left, q, qd);
      default:
        return from_hip(Leg::Right, q, qd);
    }
  }
};

TEST_F(KinematicsTest, HandComputedPostures) {
  // Standing straight: feet together, swing ankle at the stance ankle; hanging: ankle 0.79 m
  // straight below the hip.
  EXPECT_LT(swing(Support::LeftStance, Vec5::Zero()).r.norm(), 1e-12);
  EXPECT_LT((from_hip(Leg::Right, Vec5::Zero()).r - Vec2(0, -kLeg)).norm(), 1e-12);
  // Right hip flexed 30 deg, rest straight: the right leg swings forward about the hip, which is
  // 0.79 m above the left ankle.
  Vec5 q = Vec5::Zero();
  q[kHipR] = 30 * kDeg;
  const Vec2 forward(kLeg * 0.5, kLeg * (1 - std::sqrt(3.0) / 2));
  EXPECT_LT((swing(Support::LeftStance, q).r - forward).norm(), 1e-12);
  // The same posture on the right stance leg: the whole exo tilts back over the right ankle, the
  // hip drops, and the vertical left leg ends behind and below the right ankle.
  EXPECT_LT((swing(Support::RightStance, q).r + forward).norm(), 1e-12);
  // Trunk leaning forward 10 deg and both hips flexed 10 deg: the legs are still vertical.
  q << 10 * kDeg, 10 * kDeg, 0, 10 * kDeg, 0;
  EXPECT_LT(swing(Support::LeftStance, q).r.norm(), 1e-12);
  EXPECT_LT((from_hip(Leg::Left, q).r - Vec2(0, -kLeg)).norm(), 1e-12);
  // Left knee flexed 90 deg, hip straight, hanging: the shank points straight back.
  q << 0, 0, 90 * kDeg, 0, 0;
  EXPECT_LT((from_hip(Leg::Left, q).r - Vec2(-0.40, -0.39)).norm(), 1e-12);
}

TEST_F(KinematicsTest, JointPositionsByHand) {
  JointPositions j = joints(Support::LeftStance, Vec5::Zero());
  EXPECT_LT((j.hip - Vec2(0, kLeg)).norm(), 1e-12);
  EXPECT_LT((j.knee_L - Vec2(0, 0.40)).norm(), 1e-12);
  EXPECT_LT((j.knee_R - Vec2(0, 0.40)).norm(), 1e-12);
  EXPECT_LT(j.ankle_L.norm(), 1e-12);
  EXPECT_LT(j.ankle_R.norm(), 1e-12);
  EXPECT_LT((j.backpack_top - Vec2(0, kLeg + 0.55)).norm(), 1e-12);  // hw/x2.urdf: 0.55 m
  // Hanging, trunk leaning forward 30 deg, hips flexed 30 deg (legs vertical), right knee 90.
  const Vec5 q(30 * kDeg, 30 * kDeg, 0, 30 * kDeg, 90 * kDeg);
  j = joints(Support::Hanging, q);
  EXPECT_LT(j.hip.norm(), 1e-12);
  EXPECT_LT((j.backpack_top - 0.55 * Vec2(0.5, std::sqrt(3.0) / 2)).norm(), 1e-12);
  EXPECT_LT((j.knee_L - Vec2(0, -0.39)).norm(), 1e-12);
  EXPECT_LT((j.ankle_L - Vec2(0, -kLeg)).norm(), 1e-12);
  EXPECT_LT((j.ankle_R - Vec2(-0.40, -0.39)).norm(), 1e-12);
}

TEST_F(KinematicsTest, AgreesWithPlanarReference) {
  RandomStates states(3);
  const auto left = reference::make(Support::LeftStance);
  const auto right = reference::make(Support::RightStance);
  const auto hang = reference::make(Support::Hanging);
  for (int n = 0; n < 5; ++n) {
    const Vec5 q = states.q(), qd = states.qd();
    const std::pair<PointKinematics, const reference::Point*> cases[] = {
        {swing(Support::LeftStance, q, qd), &left.ankle_R},
        {swing(Support::RightStance, q, qd), &right.ankle_L},
        {from_hip(Leg::Left, q, qd), &hang.ankle_L},
        {from_hip(Leg::Right, q, qd), &hang.ankle_R}};
    for (const auto& [k, ref] : cases) {
      EXPECT_LT((k.r - ref->position(q)).norm(), 1e-12);
      EXPECT_LT((k.J - ref->jacobian(q)).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LT((k.rd - ref->jacobian(q) * qd).norm(), 1e-11);
      EXPECT_LT((k.Jdot_qd - ref->jdot_qd(q, qd)).norm(), 1e-10);
    }
    for (const Support s : testing::kAllSupports) {
      const auto& ref = s == Support::LeftStance ? left : s == Support::RightStance ? right : hang;
      const JointPositions j = joints(s, q);
      EXPECT_LT((j.hip - ref.hip.position(q)).norm(), 1e-12);
      EXPECT_LT((j.knee_L - ref.knee_L.position(q)).norm(), 1e-12);
      EXPECT_LT((j.knee_R - ref.knee_R.position(q)).norm(), 1e-12);
      EXPECT_LT((j.ankle_L - ref.ankle_L.position(q)).norm(), 1e-12);
      EXPECT_LT((j.ankle_R - ref.ankle_R.position(q)).norm(), 1e-12);
    }
  }
}

TEST_F(KinematicsTest, JacobianAndJdotMatchFiniteDifferences) {
  RandomStates states(5);
  const double h = 1e-6;
  for (int which = 0; which < 4; ++which) {
    for (int n = 0; n < 5; ++n) {
      const Vec5 q = states.q(), qd = states.qd();
      const PointKinematics k = point(which, q, qd);
      Mat25 J_fd;
      for (int i = 0; i < 5; ++i)
        J_fd.col(i) = (point(which, q + h * Vec5::Unit(i), qd).r -
                       point(which, q - h * Vec5::Unit(i), qd).r) /
                      (2 * h);
      EXPECT_LT((k.J - J_fd).cwiseAbs().maxCoeff(), 1e-6) << which;
      // rd = dr/dt along qd, and Jdot qd = (dJ/dt) qd along qd.
      const Vec2 rd_fd =
          (point(which, q + h * qd, qd).r - point(which, q - h * qd, qd).r) / (2 * h);
      EXPECT_LT((k.rd - rd_fd).norm(), 1e-6) << which;
      const Mat25 Jdot_fd =
          (point(which, q + h * qd, qd).J - point(which, q - h * qd, qd).J) / (2 * h);
      EXPECT_LT((k.Jdot_qd - Jdot_fd * qd).norm(), 1e-6) << which;
    }
  }
}

TEST_F(KinematicsTest, AnkleFromHipDependsOnOwnLegAndPitchOnly) {
  const Vec5 q(0.2, 0.5, 0.7, -0.3, 1.1), qd(0.3, -1, 2, 1.5, -0.5);
  Vec5 q2 = q;
  q2[kHipR] += 0.4;
  q2[kKneeR] -= 0.3;
  const PointKinematics a = from_hip(Leg::Left, q, qd), b = from_hip(Leg::Left, q2, qd);
  EXPECT_LT((a.r - b.r).norm(), 1e-15);
  EXPECT_EQ(a.J.col(kHipR).norm(), 0.0);
  EXPECT_EQ(a.J.col(kKneeR).norm(), 0.0);
  // Consistent with the stance chains: the swing ankle minus the hip from joint_positions.
  const JointPositions j = joints(Support::RightStance, q);
  EXPECT_LT((a.r - (j.ankle_L - j.hip)).norm(), 1e-12);
  EXPECT_LT((swing(Support::RightStance, q).r - j.ankle_L).norm(), 1e-12);
}

}  // namespace
}  // namespace exodyad::model
