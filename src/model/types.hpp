#pragma once
// Vocabulary of the model layer shared by every layer above it: fixed-size Eigen types for one
// exoskeleton's 5 generalized coordinates, and the names of legs and supports.
//
// Coordinates (docs/architecture.md, Conventions): q = [pitch, hip_L, knee_L, hip_R, knee_R]. pitch
// is the backpack angle from the gravity vertical, positive leaning forward; hip and knee flexion
// positive. Sagittal plane: x forward, y up.
#include <Eigen/Core>
#include <cstdint>

namespace exodyad::model {

using Vec2 = Eigen::Vector2d;
using Vec4 = Eigen::Matrix<double, 4, 1>;
using Vec5 = Eigen::Matrix<double, 5, 1>;
using Mat5 = Eigen::Matrix<double, 5, 5>;
using Mat25 = Eigen::Matrix<double, 2, 5>;

enum Coord : int { kPitch = 0, kHipL = 1, kKneeL = 2, kHipR = 3, kKneeR = 4 };

enum class Leg : std::uint8_t { Left, Right };

// Which foot is the root of the dynamics. Hanging: the exo pivots about the hip axis (a revolute
// "base pitch" joint there), both legs free.
enum class Support : std::uint8_t { LeftStance, RightStance, Hanging };

const char* to_string(Leg leg);
const char* to_string(Support support);

}  // namespace exodyad::model
