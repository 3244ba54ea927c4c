#pragma once
// One simulated exo driven by the control layer as the engine will drive it: sensors ->
// control::ExoMeasurement -> StateEstimator -> Wecc (the controller's model: the URDF defaults
// with the X2's rotor inertia). The strain gauges' offsets are taken as zeroed at start-up.
#include <memory>

#include "control/state_estimator.hpp"
#include "control/wecc.hpp"
#include "sim_fixture.hpp"

namespace exodyad::sim::testing {

inline control::ExoMeasurement measurement(const SimulatedExo& exo) {
  const SimulatedSensors& s = exo.sensors();
  control::ExoMeasurement m;
  m.q_joint = s.joint_position;
  m.qd_joint = s.joint_velocity;
  m.tau_strain = s.strain_torque - exo.sensor_model().strain_offset();
  m.tau_motor = s.motor_torque;
  m.foot_force[0] = s.foot_force[0];
  m.foot_force[1] = s.foot_force[1];
  m.imu_orientation = s.imu_orientation;
  m.imu_gyro = s.imu_gyro;
  return m;
}

class WeccWalker {
 public:
  WeccWalker(const SimulatedExoConfig& config, const UserProfile& user)
      : WeccWalker(config, user, control::EstimatorConfig{}, control::WeccConfig{}) {}
  // With other estimator and WECC settings (the rotor inertia is always the model's).
  WeccWalker(const SimulatedExoConfig& config, const UserProfile& user,
             const control::EstimatorConfig& estimator, const control::WeccConfig& wecc)
      : exo(config, user),
        model_(load(config)),
        estimator_(*model_, estimator),
        wecc_(wecc_config(*model_, wecc)) {}

  // Estimation for this tick (call before the coupling reads q() and qd()).
  void estimate() { estimator_.step(measurement(exo), exo.config().control_period, state_); }
  const Vec5& q() const { return state_.q; }
  const Vec5& qd() const { return state_.qd; }
  // WECC renders the desired interaction torque, the exo advances.
  void command_and_step(const Vec5& tau_int_desired) { exo.step(command(tau_int_desired)); }
  // The motor command for the last estimate (without stepping the exo).
  const Vec4& command(const Vec5& tau_int_desired) {
    wecc_.step(state_, tau_int_desired, exo.config().control_period, out_);
    return out_.motor_torque;
  }
  const control::WeccOutput& output() const { return out_; }
  const control::ExoState& state() const { return state_; }

  SimulatedExo exo;

 private:
  static std::unique_ptr<const model::ExoModel> load(const SimulatedExoConfig& config) {
    model::ModelParameters p;
    p.rotor_inertia = Vec4::Constant(1.9);  // CORC's G
    return model::ExoModel::load(config.urdf, p);
  }
  static control::WeccConfig wecc_config(const model::ExoModel& model,
                                         const control::WeccConfig& base) {
    control::WeccConfig c = base;
    c.rotor_inertia = model.rotor_inertia();
    return c;
  }
  std::unique_ptr<const model::ExoModel> model_;
  control::StateEstimator estimator_;
  control::Wecc wecc_;
  control::ExoState state_;
  control::WeccOutput out_;
};

}  // namespace exodyad::sim::testing
