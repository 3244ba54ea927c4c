#pragma once
// Friction feed-forward per joint: Coulomb + viscous, on the drive side of the strain gauges.
//
// As CORC compensates the X2 (X2Robot::updateFrictionTorque): above a velocity threshold (1 deg/s)
// the Coulomb sign follows the motion, c1 sign(qd) + c0 qd; below it the sign follows the intent
// (the direction the controller wants to move, i.e. the interaction-torque error), so a joint at
// rest is helped to break away in the direction it is pushed. The intent sign is ramped over a
// small deadband so that a noisy intent near zero does not chatter between +c1 and -c1.

#include <Eigen/Core>

namespace exodyad::control {

struct FrictionConfig {
  using Vec4 = Eigen::Matrix<double, 4, 1>;
  // CORC's identified friction (x2_params.yaml), per joint L hip, L knee, R hip, R knee.
  Vec4 viscous = Vec4(5.01, 3.26, 4.30, 4.45);       // c0, Nm s/rad
  Vec4 coulomb = Vec4(4.58, 4.67, 3.25, 5.16);       // c1, Nm
  double velocity_threshold = 0.017453292519943295;  // rad/s (1 deg/s)
  double intent_deadband = 0.5;  // Nm of intent over which the Coulomb sign ramps from -1 to +1
  double scale = 1.0;            // fraction of the model compensated, in [0, 1]

  void validate() const;  // throws std::invalid_argument naming the field and the reason
};

// qd: joint velocities (rad/s); intent: per joint, positive = wants to move in +q.
Eigen::Matrix<double, 4, 1> friction_feedforward(const FrictionConfig& config,
                                                 const Eigen::Matrix<double, 4, 1>& qd,
                                                 const Eigen::Matrix<double, 4, 1>& intent);

}  // namespace exodyad::control
