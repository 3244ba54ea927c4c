#pragma once
// The exoskeleton model: one X2 as a planar mechanism with three supports (left stance, right
// stance, hanging), loaded from a URDF (hw/x2.urdf) with per-device parameters on top, computed
// with Orocos KDL chains built from the URDF (no kdl_parser).
//
// Model/Data split: ExoModel is immutable after load(); ModelData is the preallocated workspace
// of one thread. The per-call functions below allocate nothing, do no I/O and read no clock.
//
// The URDF must contain exactly these elements (they are what an error message names):
//   links:  hip_frame (massless root at the hip axis), backpack, backpack_top (massless marker),
//           left_thigh, left_shank, left_foot (massless, at the ankle), right_thigh, right_shank,
//           right_foot
//   joints: backpack_pitch  continuous hip_frame -> backpack,      axis (0  1 0), origin 0
//           backpack_top_mount fixed backpack -> backpack_top,    origin (0 0 h), h > 0
//           left_hip/right_hip revolute backpack -> *_thigh,      axis (0 -1 0), origin 0
//           left_knee/right_knee revolute *_thigh -> *_shank,     axis (0  1 0), origin (0 0
//           -L_thigh) left_ankle/right_ankle fixed *_shank -> *_foot,       origin (0 0 -L_shank)
// URDF frames: x forward, z up, rotations about y (our planar y is the URDF z). Lateral (y)
// offsets are ignored: the model is the sagittal projection. All origins have zero rotation.
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "model/gait.hpp"
#include "model/types.hpp"

namespace exodyad::model {

// Gravitational acceleration of the model, m/s^2 (along -y).
inline constexpr double kGravity = 9.81;

struct SegmentInertia {    // a planar rigid body attached to a segment
  double mass = 0;         // kg
  double com_along = 0;    // m from the proximal joint along the segment (thigh: hip->knee,
                           // shank: knee->ankle, backpack: hip->up the trunk)
  double com_normal = 0;   // m perpendicular, positive = anterior (forward)
  double inertia_com = 0;  // kg m^2 about the COM, about the sagittal axis
};

struct ModelParameters {  // per device, from the hardware description; unset = URDF
  std::optional<double> thigh_length, shank_length;      // m, both legs
  std::optional<SegmentInertia> backpack, thigh, shank;  // replace the URDF's inertial values
                                                         // (thigh, shank: both legs)
  SegmentInertia backpack_payload, thigh_payload, shank_payload;  // ADDED rigidly to both legs
                                                                  // (the user's body in the
                                                                  // simulator); default none
  Vec4 rotor_inertia = Vec4::Zero();  // reflected rotor inertia per joint, kg m^2 (NOT in M)
};

// Bad URDF or parameters. The message names the file and the element:
// "hw/x2.urdf: link 'left_thigh': mass must be > 0 (got -1)".
class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The five rigid bodies of the model, in this order wherever a list of them appears.
enum class Body : std::uint8_t { Backpack, LeftThigh, LeftShank, RightThigh, RightShank };
const char* to_string(Body body);  // the URDF link name

class ExoModel {
 public:
  // Loads and checks the URDF, applies the parameters, builds the KDL chains. Throws ModelError
  // (nothing is half-built). Start-up only and not concurrently with other urdfdom users: it
  // redirects console_bridge's global log for the duration of the parse to collect the reason.
  static std::unique_ptr<const ExoModel> load(const std::filesystem::path& urdf,
                                              const ModelParameters& params = {});
  ~ExoModel();
  ExoModel(const ExoModel&) = delete;
  ExoModel& operator=(const ExoModel&) = delete;

  double thigh_length() const;
  double shank_length() const;
  double backpack_height() const;  // hip axis to backpack_top, m (plots only)
  const Vec4& rotor_inertia() const;
  // The body as the model uses it: URDF or override, plus the payload (parallel-axis theorem).
  const SegmentInertia& body(Body body) const;
  double total_mass() const;
  const std::filesystem::path& urdf_path() const;

  struct Impl;  // KDL chains and the coordinate maps (src/model/chains.hpp)
  const Impl& impl() const { return *impl_; }

 private:
  explicit ExoModel(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Per-thread workspace for one ExoModel (KDL solvers and arrays, preallocated). It serves only the
// model it was built for (the functions below refuse any other); the model must outlive it.
class ModelData {
 public:
  explicit ModelData(const ExoModel& model);
  ~ModelData();
  ModelData(ModelData&&) noexcept;
  ModelData& operator=(ModelData&&) noexcept;

  struct Workspace;
  Workspace& workspace() { return *ws_; }
  const ExoModel& model() const { return *model_; }
  // Built for `model` and not moved from: what every function below checks first.
  bool serves(const ExoModel& model) const { return model_ == &model && ws_ != nullptr; }

 private:
  const ExoModel* model_;
  std::unique_ptr<Workspace> ws_;
};

struct Dynamics {  // M qdd + Cqd + g = generalized forces (link side, rotor inertia excluded)
  Mat5 M;
  Vec5 Cqd;
  Vec5 g;
};
struct PointKinematics {  // r(q), rd = J qd, and Jdot qd (so rdd = J qdd + Jdot_qd)
  Vec2 r;
  Vec2 rd;
  Mat25 J;
  Vec2 Jdot_qd;
};
struct JointPositions {
  Vec2 hip, knee_L, knee_R, ankle_L, ankle_R, backpack_top;
};

// All of these: no allocation, no I/O, no exception (they run in the real-time tick), and they
// return true. What they cannot compute from, they refuse the same way in every build: every
// output is NaN and the result is false. That is a `data` that does not serve `model` (built for
// another model, or moved from), a support a function has no chain for, and a failed KDL solver.
// NaN is the value the layers above already treat as a fault (the coupling's input check, the
// supervisor's non-finite torque check), so a caller in the tick need not test the result.
bool compute_dynamics(const ExoModel& model, ModelData& data, Support support, const Vec5& q,
                      const Vec5& qd, Dynamics& out);
// alpha * LeftStance + (1 - alpha) * RightStance, alpha clamped to [0,1] (NaN counts as 0).
bool compute_blended_dynamics(const ExoModel& model, ModelData& data, double alpha, const Vec5& q,
                              const Vec5& qd, Dynamics& out);
// Swing ankle relative to the stance ankle, gravity-aligned axes. `stance` must be LeftStance or
// RightStance (the swing ankle is the other one); Hanging is refused.
bool swing_ankle(const ExoModel& model, ModelData& data, Support stance, const Vec5& q,
                 const Vec5& qd, PointKinematics& out);
// One ankle relative to the hip joint centre, gravity-aligned axes (the hip-centred frame of the
// paper's visual feedback); depends on pitch and that leg's hip and knee only.
bool ankle_from_hip(const ExoModel& model, ModelData& data, Leg leg, const Vec5& q, const Vec5& qd,
                    PointKinematics& out);
// The positions alone (no velocity, Jacobian or its derivative): the same r as above, for what
// needs no more (the log's ankle columns); refused as above, with NaN coordinates.
Vec2 swing_ankle_position(const ExoModel& model, ModelData& data, Support stance, const Vec5& q);
Vec2 ankle_position_from_hip(const ExoModel& model, ModelData& data, Leg leg, const Vec5& q);
// In the frame of the given support: stance ankle at the origin, or the hip for Hanging.
bool joint_positions(const ExoModel& model, ModelData& data, Support support, const Vec5& q,
                     JointPositions& out);
// Gravitational potential energy sum(m g y_com), J, in the frame of the support (stance ankle
// or hip at y = 0); NaN when refused. With 0.5 qd^T M qd it gives the mechanical energy
// (passivity checks).
double potential_energy(const ExoModel& model, ModelData& data, Support support, const Vec5& q);

}  // namespace exodyad::model
