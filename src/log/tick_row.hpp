#pragma once
// One row of a trial log: what the real-time loop knows about one exoskeleton after one tick.
// A fixed-size POD (trivially copyable, no pointers or strings) so the loop can copy it into the
// log ring without allocating; the writer thread turns it into one CSV line (log/csv.hpp, whose
// column table is documented column by column in exodyad-logs(5)). All values in SI.
//
// Coordinates (docs/architecture.md, Conventions): q = [pitch, hip_L, knee_L, hip_R, knee_R], hip
// and knee flexion positive; actuated joints (Vec4 order) = [hip_L, knee_L, hip_R, knee_R]. Planar
// vectors (x, y): x forward, y up, gravity-aligned axes.
#include <array>
#include <cstdint>
#include <type_traits>

#include "model/gait.hpp"

namespace exodyad::log {

inline constexpr int kExoA = 0;
inline constexpr int kExoB = 1;

// TickRow::coupling_flags bits (from coupling::CouplingOutput / ChannelReport of the channel
// acting on this exo).
enum CouplingFlag : std::uint32_t {
  kSaturatedShift = 0,    // bits 0..4: component i of the desired tau_int clamped to its limit
  kRateLimitedShift = 8,  // bits 8..12: component i held to the per-tick rate bound
  kCouplingRamping = 1u << 16,     // applied gains or the task fade still moving to the target
  kCouplingInputFault = 1u << 17,  // a non-finite coupling input or dt: see Coupling::step
};

struct TickRow {
  // Identity.
  std::int64_t tick = 0;     // tick index since the session started (the same for both exos)
  double time = 0;           // s since the session started, the engine's time base
  std::int32_t trial = 0;    // 1-based trial index (TrialInfo::index); 0 = between trials
  std::uint8_t exo = kExoA;  // 0 = user A, 1 = user B

  // Gait state (model::GaitState as control estimated it this tick).
  model::Contact contact = model::Contact::Flying;
  bool heel_strike = false;                       // true on the tick a heel strike was detected
  model::Leg heel_strike_leg = model::Leg::Left;  // valid when heel_strike
  double stance_factor = 0.5;                     // alpha in [0,1]: 1 = left stance, 0 = right

  // State, rad and rad/s: [pitch, hip_L, knee_L, hip_R, knee_R].
  std::array<double, 5> q{};
  std::array<double, 5> qd{};
  // Interaction torque the user applies to the exo, Nm (5: pitch entry, then the joints).
  std::array<double, 5> tau_int{};          // measured (estimate from the strain gauges)
  std::array<double, 5> tau_int_desired{};  // the coupling's desired tau_int (after fade/limits)
  std::array<double, 4> tau_motor{};        // WECC motor torque command, Nm [hip_L..knee_R]
  std::array<double, 2> foot_force{};       // left, right foot sensor (N or calibrated units)

  // WECC (control::WeccOutput).
  std::uint32_t limits_active = 0;      // active-limit bitmask per joint and kind (control's bits)
  std::int16_t solver_status = 0;       // control's solver status code, 0 = solved
  std::uint16_t solver_iterations = 0;  // active-set iterations (or Ipopt iterations)

  // Coupling acting on this exo (coupling::ChannelReport of this user's channel).
  std::array<double, 4> coupling_k{};   // applied joint stiffness, Nm/rad [hip_L..knee_R]
  std::array<double, 4> coupling_c{};   // applied joint damping, Nm s/rad
  std::array<double, 4> coupling_q0{};  // applied neutral angle of q_A - q_B, rad
  std::array<double, 2> task_k{};       // applied task stiffness (x, y), N/m
  std::array<double, 2> task_c{};       // applied task damping (x, y), N s/m
  std::array<double, 2> task_r0{};      // applied task neutral of r_A - r_B (x, y), m
  double task_fade = 0;                 // task-space fade factor [0,1]
  double passivity_energy = 0;          // J, passivity observer (< 0: energy injected)
  double passivity_damping = 0;         // Nm s/rad added by the passivity controller this tick
  double tank_level = 0;                // J, energy tank level of the active part
  std::uint32_t coupling_flags = 0;     // CouplingFlag bits

  // Ankle positions (model kinematics, so the report needs no model): m.
  bool swing_valid = false;                  // single stance: swing_ankle is meaningful
  model::Leg stance_leg = model::Leg::Left;  // the stance leg of swing_ankle
  std::array<double, 2> swing_ankle{};       // swing ankle relative to the stance ankle (x, y)
  std::array<double, 2> ankle_l_from_hip{};  // left ankle relative to the hip centre (x, y)
  std::array<double, 2> ankle_r_from_hip{};  // right ankle relative to the hip centre (x, y)
};

static_assert(std::is_trivially_copyable_v<TickRow>);
static_assert(std::is_standard_layout_v<TickRow>);

}  // namespace exodyad::log
