#pragma once
// What control reads from one exoskeleton per tick and what its estimation produces.

#include <Eigen/Geometry>

#include "model/gait.hpp"
#include "model/model.hpp"
#include "model/types.hpp"

namespace exodyad::control {

using model::Vec4;
using model::Vec5;

// Per exo measurement in SI, produced by the devices layer from CAN (or by the simulator).
struct ExoMeasurement {
  Vec4 q_joint = Vec4::Zero();   // rad, anatomical (flexion positive), L hip, L knee, R hip, R knee
  Vec4 qd_joint = Vec4::Zero();  // rad/s, from the drives
  Vec4 tau_strain = Vec4::Zero();     // Nm, calibrated strain gauges: what the link receives from
                                      // the drive
  Vec4 tau_motor = Vec4::Zero();      // Nm, the drives' torque actual (for the log)
  double foot_force[2] = {0.0, 0.0};  // left, right; sensor units, thresholds in GaitConfig
  Eigen::Quaterniond imu_orientation = Eigen::Quaterniond::Identity();  // see control/imu.hpp
  Eigen::Vector3d imu_gyro = Eigen::Vector3d::Zero();                   // rad/s, IMU frame
};

// Estimation output per exo per tick: the input of the coupling and of WECC.
struct ExoState {
  Vec5 q = Vec5::Zero();    // [pitch, hip L, knee L, hip R, knee R], rad
  Vec5 qd = Vec5::Zero();   // filtered, rad/s
  Vec5 qdd = Vec5::Zero();  // filtered, rad/s^2 (WECC's incremental VMC starts from it)
  model::GaitState gait;
  Vec5 tau_int = Vec5::Zero();  // estimated interaction torque (the user on the exo), filtered, Nm
  // The dynamics used for the estimate (stance-blended, or hanging while flying), at q and qd;
  // WECC reuses them so that the model is evaluated once per tick.
  model::Dynamics dynamics{model::Mat5::Identity(), Vec5::Zero(), Vec5::Zero()};
  bool imu_valid = false;  // false: the pitch is the last valid one (or 0 before any)
  bool valid = false;      // all fields finite and the model evaluated
};

}  // namespace exodyad::control
