#pragma once
// Backpack pitch and pitch rate from the backpack IMU's orientation quaternion and gyro.
//
// Conventions: the IMU quaternion rotates IMU-frame vectors into a world frame whose z axis points
// up (against gravity); the gyro is the angular velocity in the IMU frame, rad/s. The backpack
// frame is x forward, y to the wearer's left, z up along the trunk. pitch (q[0]) is the
// trunk angle from the gravity vertical in the sagittal plane, 0 upright, positive leaning
// forward, i.e. a positive rotation about the backpack's left (y) axis. It is measured in the
// sagittal plane, so it is independent of heading (yaw).

#include <Eigen/Geometry>

namespace exodyad::control {

struct ImuMounting {
  // Orientation of the backpack frame expressed in the IMU frame (identity when the IMU's axes
  // are forward, left, up). From the hardware description.
  Eigen::Quaterniond backpack_in_imu = Eigen::Quaterniond::Identity();
  double pitch_offset = 0.0;  // rad, subtracted: the IMU reading when the trunk is upright
};

struct BackpackPitch {
  double pitch = 0.0;  // rad
  double rate = 0.0;   // rad/s
  bool valid = false;  // false: a non-finite or non-unit quaternion, a non-finite gyro, or the
                       // trunk lying on its side (the sagittal plane is undefined)
};

BackpackPitch backpack_pitch(const ImuMounting& mounting, const Eigen::Quaterniond& orientation,
                             const Eigen::Vector3d& gyro);

}  // namespace exodyad::control
