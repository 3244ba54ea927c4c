#pragma once
// The names of one exoskeleton's coordinates, joints, legs and contacts: the one table every
// layer spells them from. Each thing has one spelling per audience (docs/architecture.md,
// Conventions):
//   token     log columns ("q_hip_l"), parameter-change keys, the log's contact names; written by
//             the log layer and read back by analysis, so they are part of the file format;
//   key       hardware-description keys ("A.drives.left_hip") and the URDF's joint names;
//   protocol  the protocol language's per-joint keys ("neutral_deg = { hip_left = 10 }");
//   text      messages and reports for people ("left hip").
// Coordinates are indexed by model::Coord (q = [pitch, hip_L, knee_L, hip_R, knee_R]); the four
// actuated joints (Vec4 order) are coordinates 1..4, the order of every per-joint array.
#include <array>

#include "model/gait.hpp"
#include "model/types.hpp"

namespace exodyad::model {

inline constexpr int kCoordCount = 5;
inline constexpr int kJointCount = 4;

inline constexpr std::array<const char*, kCoordCount> kCoordTokens{"pitch", "hip_l", "knee_l",
                                                                   "hip_r", "knee_r"};
inline constexpr std::array<const char*, kCoordCount> kCoordKeys{
    "backpack", "left_hip", "left_knee", "right_hip", "right_knee"};
inline constexpr std::array<const char*, kCoordCount> kCoordTexts{"pitch", "left hip", "left knee",
                                                                  "right hip", "right knee"};
// Per joint (no pitch): the protocol language names the side last.
inline constexpr std::array<const char*, kJointCount> kJointProtocolKeys{"hip_left", "knee_left",
                                                                         "hip_right", "knee_right"};

// A joint's kind, for keys and reports that apply to both sides ("hip.K", "peak_flexion hip").
inline constexpr std::array<const char*, 2> kJointKinds{"hip", "knee"};
constexpr int joint_kind(int joint) { return joint % 2; }  // 0 hip, 1 knee
constexpr Leg joint_leg(int joint) { return joint < 2 ? Leg::Left : Leg::Right; }

// Per joint (0..3, Vec4 order); "?" for an index out of range, so a message never reads past
// the table.
constexpr const char* joint_token(int joint) {
  return joint >= 0 && joint < kJointCount ? kCoordTokens[joint + 1] : "?";
}
constexpr const char* joint_key(int joint) {
  return joint >= 0 && joint < kJointCount ? kCoordKeys[joint + 1] : "?";
}
constexpr const char* joint_text(int joint) {
  return joint >= 0 && joint < kJointCount ? kCoordTexts[joint + 1] : "?";
}

// Legs, indexed by Leg: "left"/"right" in keys and text, "L"/"R" as the log's token.
inline constexpr std::array<const char*, 2> kLegTexts{"left", "right"};
inline constexpr std::array<const char*, 2> kLegTokens{"L", "R"};

// Contacts, indexed by Contact (Flying, LeftStance, RightStance, DoubleStance).
inline constexpr std::array<const char*, 4> kContactTokens{"flying", "left_stance", "right_stance",
                                                           "double_stance"};
inline constexpr std::array<const char*, 4> kContactTexts{"flying", "left stance", "right stance",
                                                          "double stance"};

}  // namespace exodyad::model
