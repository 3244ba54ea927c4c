#pragma once
// One simulated X2 with its user on a treadmill: the simulated dyad's physics. X2Nodes wraps
// it in CANopen slave nodes (x2_nodes*) and runs two of them as the dyad (sim_dyad*).
//
// Plant (per exo, q = [pitch, hip_L, knee_L, hip_R, knee_R], point feet on the belt):
//   (M + S' J_r S) qdd + C qd + g = S' (u - f(qd) + tau_stop) + tau_human + e_pitch tau_ext
// with M, C, g of the exo PLUS the user's body segments (payloads), J_r the reflected rotor
// inertia and f the drive friction (Coulomb, smoothed, plus viscous), both on the drive side of
// the strain gauge, u the motor torque after the drive's saturation, tau_stop the end stops,
// tau_human the user's muscles (Walker), tau_ext a push on the backpack (fault hook). The exo's
// own parameters are the plant's (SimulatedExoConfig::exo, exo_mass_scale), independent of the
// controller's model, so a model error can be set up.
//
// Support (a documented simplification of the closed chain of double stance): M, C, g are the
// left-stance and right-stance models blended by the stance factor alpha, the left foot's share
// of the body weight (model::compute_blended_dynamics, the control layer's own double-stance
// model). alpha follows the walker's phase: the weight moves to the leading foot during the
// double stance after each heel strike and is fully on it in single stance, so alpha is
// continuous and only the landing itself is an event: at a heel strike (the phase crossing 0 for
// the left foot, 0.5 for the right) the landing ankle stops in an inelastic impact
// (sim/impact.hpp). The ground is not a constraint for a swing foot (its height at touchdown is
// reported, not enforced).
//
// Each control period (step()): M, C qd and g once, at the period's start; then `substeps` of a
// linearly implicit Euler in which the stiff forces (friction, the user's impedance, ankle and
// balance, end stops) are re-evaluated and taken implicitly: (Mb + h D + h^2 K) qdd =
// F - h K qd - C qd - g, qd += h qdd, q += h qd.
//
// What the strain gauges measure: tau_strain = u - J_r qdd - f(qd) (what the link receives from
// the drive). The true interaction torque (human -> exo, the tau_int sign) is defined as the
// control layer estimates it, with the plant's exo alone (blended like the plant):
//   tau_int = M_exo qdd + C_exo qd + g_exo - S' tau_strain.
// The user feels -tau_int, and his phase responds to it.
//
// Treadmill: the ankle of the last heel strike moves backward with the belt; at each heel strike
// the landing ankle's place becomes the new reference. Positions in the treadmill frame are
// diagnostics (world_joint_positions()); the users do not regulate their place on the belt.
//
// Allocation-free per step after construction; deterministic for a given seed.
#include <cstdint>
#include <filesystem>
#include <memory>

#include "model/model.hpp"
#include "sim/impact.hpp"
#include "sim/sensors.hpp"
#include "sim/user_profile.hpp"
#include "sim/visual_mailbox.hpp"
#include "sim/walker.hpp"

namespace exodyad::sim {

struct FrictionModel {
  // CORC's x2 configuration (c0, c1), per joint L hip, L knee, R hip, R knee.
  Vec4 viscous = Vec4(5.01, 3.26, 4.30, 4.45);  // c0, Nm s/rad
  Vec4 coulomb = Vec4(4.58, 4.67, 3.25, 5.16);  // c1, Nm
  double smoothing_velocity = 0.005;            // rad/s: Coulomb as c1 tanh(qd / v)
};

struct SimulatedExoConfig {
  std::filesystem::path urdf;  // hw/x2.urdf
  // The plant's own exo parameters (the payload fields are ignored: the user's body is added).
  model::ModelParameters exo;
  // Multiplies the mass and inertia of every exo body (a model error the controller does not
  // know of). With a value other than 1 the exo's thigh and shank become overrides taken from
  // the left leg.
  double exo_mass_scale = 1.0;
  Vec4 rotor_inertia = Vec4::Constant(1.9);  // kg m^2, reflected (CORC's G)
  FrictionModel friction;
  // Saturation of the drives (the lab's 100 Nm torque trip; docs/hardware.md, Limits).
  Vec4 motor_torque_max = Vec4::Constant(100.0);  // Nm
  // Mechanical end stops (the X2's ranges: hip -40..120 deg, knee 0..120 deg), stiff springs.
  Vec4 stop_min = Vec4(-0.6981317007977318, 0.0, -0.6981317007977318, 0.0);  // rad
  Vec4 stop_max = Vec4::Constant(2.0943951023931953);                        // rad
  double stop_stiffness = 2000.0;                                            // Nm/rad
  double stop_damping = 50.0;                                                // Nm s/rad
  double belt_speed = 0.8 / 3.6;  // m/s (the paper: 0.8 km/h)
  double control_period = 0.003;  // s (the paper's 333 Hz)
  int substeps = 3;
  double initial_phase = 0.0;  // walker phase at t = 0, [0, 1)
  bool walking = true;         // false: the user stands until walker().set_walking(true)
  bool user_active = true;     // false: a limp user (no muscle or balance torque; for tests)
  SensorConfig sensors;
  // The nodes' serial numbers (0x1018:04) are this plus the node id: another value is another
  // set of devices (a calibration made with other devices).
  std::uint32_t serial_base = 0;
  std::uint64_t seed = 1;

  void validate() const;  // throws std::invalid_argument naming the field
};

// The true state after a step, for tests and diagnostics.
struct PlantTruth {
  double time = 0;  // s
  Vec5 q = Vec5::Zero(), qd = Vec5::Zero();
  Vec5 qdd = Vec5::Zero();     // of the last substep
  double stance_factor = 0.5;  // left foot's share of the weight (1 = left stance)
  model::Support support = model::Support::LeftStance;  // the foot carrying more
  double phase = 0, phase_rate = 0;                     // cycles, cycles/s
  bool heel_strike = false;                             // during this step
  model::Leg heel_strike_leg = model::Leg::Left;
  double heel_strike_time = 0;     // s, of the last heel strike
  std::uint64_t heel_strikes = 0;  // since construction
  ImpactResult last_impact;
  Vec5 tau_int = Vec5::Zero();       // human -> exo, Nm (see above; includes tau_stop)
  Vec4 tau_strain = Vec4::Zero();    // drive -> link, Nm
  Vec4 tau_motor = Vec4::Zero();     // applied after saturation, Nm
  Vec4 tau_friction = Vec4::Zero();  // Nm
  Vec4 tau_stop = Vec4::Zero();      // Nm, of the end stops (between the exo's links; in tau_int)
  Vec5 tau_human = Vec5::Zero();     // the user's generalized force (Walker's HumanTorques), Nm
  bool balance_saturated = false;
  Vec5 q_ref = Vec5::Zero(), qd_ref = Vec5::Zero();  // the user's reference now
  std::array<double, 2> foot_load{};                 // N, [left, right]
  double stance_ankle_x = 0;         // m, treadmill frame, of the foot that struck last
  std::uint8_t motor_saturated = 0;  // bit j: joint j's command was clamped (or not finite)
};

class SimulatedExo {
 public:
  // Loads the models (throws model::ModelError for a bad URDF, std::invalid_argument for a bad
  // configuration or profile) and places the user on his pattern at the initial phase.
  SimulatedExo(const SimulatedExoConfig& config, const UserProfile& user);
  ~SimulatedExo();
  SimulatedExo(const SimulatedExo&) = delete;
  SimulatedExo& operator=(const SimulatedExo&) = delete;

  // One control period with the motor torque command (Nm, anatomical, [hip L, knee L, hip R,
  // knee R]); afterwards sensors() and truth() describe the end of the period.
  void step(const Vec4& motor_torque_command);

  const SimulatedSensors& sensors() const { return sensors_; }
  const PlantTruth& truth() const { return truth_; }
  const SimulatedExoConfig& config() const { return config_; }
  Walker& walker() { return *walker_; }
  const Walker& walker() const { return *walker_; }
  const model::ExoModel& plant_model() const { return *plant_; }  // exo + user
  const model::ExoModel& exo_model() const { return *exo_; }      // the plant's exo alone
  const model::ExoModel& body_model() const { return *body_; }    // the user alone
  double total_mass() const { return plant_->total_mass(); }      // kg, exo + user
  // Joint positions in the treadmill frame (x forward, y up, belt at y = 0). Diagnostics.
  void world_joint_positions(model::JointPositions& out);

  // Visual feedback: the path the display shows this exo's user, from any one thread; the user
  // sees it from the next control period on (step() empties the mailbox first). show: throws
  // std::invalid_argument, before anything is queued, for a path the walker refuses.
  void show_visual_reference(const VisualReference& reference) {
    walker_->check_visual_reference(reference);
    visual_mailbox_.post_show(reference);
  }
  void clear_visual_reference() { visual_mailbox_.post_clear(); }
  // Shown paths a newer one replaced before the user saw them (a producer faster than the plant).
  std::uint64_t visual_references_dropped() const { return visual_mailbox_.dropped(); }

  // Fault injection (exodyad-safety(7)).
  void stick_strain_gauge(int joint) { sensor_model_.set_gauge_fault(joint, GaugeFault::Stuck); }
  void saturate_strain_gauge(int joint, bool positive = true) {
    sensor_model_.set_gauge_fault(joint, GaugeFault::Saturated, positive);
  }
  // An external torque on the backpack pitch (a push; positive tilts forward), Nm; 0 removes it.
  void set_backpack_torque(double torque) { external_pitch_torque_ = torque; }
  // Forces the backpack toward a pitch (rad) with a stiff spring-damper (someone tilting it),
  // until release_backpack_pitch().
  void impose_backpack_pitch(double pitch);
  void release_backpack_pitch() { imposed_pitch_active_ = false; }
  void set_button(Button button, bool pressed) { sensor_model_.set_button(button, pressed); }
  void release_dead_man() { set_button(Button::Green, false); }
  void press_estop() { set_button(Button::Red, true); }
  const SensorModel& sensor_model() const { return sensor_model_; }

 private:
  void substep(double h, const Vec4& u);
  void publish();  // truth_ and sensors_ from the state
  void heel_strike(model::Leg leg);

  SimulatedExoConfig config_;
  std::unique_ptr<const model::ExoModel> exo_, plant_, body_;
  std::unique_ptr<model::ModelData> exo_data_, plant_data_;
  std::unique_ptr<Walker> walker_;
  VisualMailbox visual_mailbox_;
  SensorModel sensor_model_;
  SimulatedSensors sensors_;
  PlantTruth truth_;

  Vec5 q_ = Vec5::Zero(), qd_ = Vec5::Zero();
  model::Leg last_strike_ = model::Leg::Left;  // whose ankle stance_ankle_x_ is
  model::Dynamics dyn_, dyn_exo_;
  double time_ = 0;
  double stance_ankle_x_ = 0;
  double external_pitch_torque_ = 0;
  bool imposed_pitch_active_ = false;
  double imposed_pitch_ = 0;
  double gravity_weight_ = 0;  // N, exo + user
};

}  // namespace exodyad::sim
