#include "sim/user_profile.hpp"

#include <array>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "model/chains.hpp"  // model::combine (parallel-axis theorem)

namespace exodyad::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// The pattern must stay inside the X2's range: hip -40..120 deg, knee 0..120 deg.
constexpr double kHipMin = -40 * kDeg, kHipMax = 120 * kDeg;
constexpr double kKneeMin = 0.0, kKneeMax = 120 * kDeg;

// Winter 2009, Table 4.1 (segment mass / body mass, COM / segment length from the proximal end,
// radius of gyration about the COM / segment length); thigh, shank and foot.
constexpr double kThighMass = 0.100, kThighCom = 0.433, kThighGyration = 0.323;
constexpr double kShankMass = 0.0465, kShankCom = 0.433, kShankGyration = 0.302;
constexpr double kFootMass = 0.0145;
// Head, arms and trunk (HAT): 0.678 of the body mass, COM at 0.626 of the greater-trochanter to
// glenohumeral length from the trochanter, radius of gyration 0.496 of it; that length is
// (0.818 - 0.530) H from Winter's segment-length figure (after Drillis and Contini). The
// direction of the COM fraction is uncertain (0.374 from the other end would put the COM 13 cm
// lower for a 1.8 m user).
constexpr double kHatMass = 0.678, kHatCom = 0.626, kHatGyration = 0.496, kHatLength = 0.288;
// Foot COM relative to the ankle (uncertain, from Winter's foot length 0.152 H and ankle height
// 0.039 H): half the ankle height below it, a quarter of the foot length ahead of it; radius of
// gyration 0.475 of the ankle-to-toe length (about 0.114 H).
constexpr double kFootBelowAnkle = 0.0195, kFootAheadOfAnkle = 0.038, kFootGyration = 0.054;

struct Checker {
  const UserProfile& u;
  void require(bool ok, const char* field, const char* what, double got) const {
    if (ok) return;
    std::ostringstream msg;
    msg << "user profile '" << u.name << "': " << field << " " << what << " (got " << got << ")";
    throw std::invalid_argument(msg.str());
  }
  void positive(const char* field, double v) const { require(v > 0, field, "must be > 0", v); }
  void non_negative(const char* field, double v) const {
    require(v >= 0, field, "must be >= 0", v);
  }
  void finite(const char* field, double v) const {
    require(std::isfinite(v), field, "must be finite", v);
  }
};

}  // namespace

void UserProfile::validate() const {
  const Checker c{*this};
  for (const auto& f : user_profile_fields()) c.finite(f.name, this->*f.member);
  c.require(height >= 1.0 && height <= 2.3, "height", "must be in [1.0, 2.3] m", height);
  c.require(mass >= 30 && mass <= 200, "mass", "must be in [30, 200] kg", mass);
  c.require(stride_time >= 0.5 && stride_time <= 5.0, "stride_time", "must be in [0.5, 5] s",
            stride_time);
  c.require(stance_fraction >= GaitPattern::kMinStanceFraction &&
                stance_fraction <= GaitPattern::kMaxStanceFraction,
            "stance_fraction", "must be in [0.56, 0.75]", stance_fraction);
  c.require(stride_time_cv >= 0 && stride_time_cv <= 0.2, "stride_time_cv", "must be in [0, 0.2]",
            stride_time_cv);
  c.positive("hip_rom_scale", hip_rom_scale);
  c.positive("knee_rom_scale", knee_rom_scale);
  c.require(std::abs(trunk_lean) <= 30 * kDeg, "trunk_lean", "must be within +-30 deg (rad)",
            trunk_lean);
  c.non_negative("hip_stiffness_swing", hip_stiffness_swing);
  c.non_negative("hip_damping_swing", hip_damping_swing);
  c.non_negative("hip_stiffness_stance", hip_stiffness_stance);
  c.non_negative("hip_damping_stance", hip_damping_stance);
  c.non_negative("knee_stiffness_swing", knee_stiffness_swing);
  c.non_negative("knee_damping_swing", knee_damping_swing);
  c.non_negative("knee_stiffness_stance", knee_stiffness_stance);
  c.non_negative("knee_damping_stance", knee_damping_stance);
  c.non_negative("balance_stiffness", balance_stiffness);
  c.non_negative("balance_damping", balance_damping);
  c.positive("balance_torque_max", balance_torque_max);
  c.non_negative("ankle_stiffness", ankle_stiffness);
  c.non_negative("ankle_damping", ankle_damping);
  c.non_negative("phase_sensitivity", phase_sensitivity);
  c.positive("felt_torque_cutoff", felt_torque_cutoff);
  c.non_negative("motor_noise", motor_noise);
  c.positive("motor_noise_time", motor_noise_time);
  c.require(feedforward_scale >= 0 && feedforward_scale <= 2, "feedforward_scale",
            "must be in [0, 2]", feedforward_scale);
  c.require(adaptation_rate >= 0 && adaptation_rate <= 1, "adaptation_rate", "must be in [0, 1]",
            adaptation_rate);
  c.require(adaptation_retention >= 0 && adaptation_retention <= 1, "adaptation_retention",
            "must be in [0, 1]", adaptation_retention);
  // The scaled pattern must be a walk the X2 allows.
  const GaitPattern pattern = gait_pattern(*this);
  LegReference r;
  for (int i = 0; i < 200; ++i) {
    pattern.evaluate(i / 200.0, r);
    c.require(r.q[0] >= kHipMin && r.q[0] <= kHipMax, "hip pattern",
              "must stay within the X2's -40..120 deg (rad; check hip_rom_scale, hip_offset)",
              r.q[0]);
    c.require(r.q[1] >= kKneeMin && r.q[1] <= kKneeMax, "knee pattern",
              "must stay within the X2's 0..120 deg (rad; check knee_rom_scale, knee_offset)",
              r.q[1]);
  }
}

UserProfile paper_user_a() {
  // The defaults: the paper's user A, who walked with the larger range of motion; Winter's
  // normal-speed pattern unscaled (uncertain: slow walking usually reduces the range somewhat).
  return UserProfile{};
}

UserProfile paper_user_b() {
  // The paper's description of B in the uncoupled trial: smaller hip and knee range of motion,
  // "shorter, faster" steps, peak differences to A of about 20 deg at the hip (at ~80 % of the
  // cycle, A flexing more) and at the knee (at ~0 %, heel strike). Chosen from that description
  // alone (never from the coupled trials): ROM scales 0.6 with offsets that put the peak
  // differences where the paper saw them (hip 10 deg less flexed, landing on a knee 12 deg more
  // flexed), a stride within the estimated 1.8..2.6 s but quicker than A's, and a slightly
  // shorter stance (quicker steps). Stature: a somewhat smaller man (uncertain).
  UserProfile b;
  b.name = "B";
  b.height = 1.75;
  b.mass = 70.0;
  b.stride_time = 2.0;
  b.stance_fraction = 0.68;
  b.hip_rom_scale = 0.6;
  b.knee_rom_scale = 0.6;
  b.hip_offset = -10 * kDeg;
  b.knee_offset = 12 * kDeg;
  return b;
}

std::span<const UserProfileField> user_profile_fields() {
  using U = UserProfile;
  static constexpr std::array<UserProfileField, 30> kFields = {{
      {"height", &U::height, "m"},
      {"mass", &U::mass, "kg"},
      {"stride_time", &U::stride_time, "s"},
      {"stance_fraction", &U::stance_fraction, "1"},
      {"stride_time_cv", &U::stride_time_cv, "1"},
      {"hip_rom_scale", &U::hip_rom_scale, "1"},
      {"knee_rom_scale", &U::knee_rom_scale, "1"},
      {"hip_offset", &U::hip_offset, "rad"},
      {"knee_offset", &U::knee_offset, "rad"},
      {"trunk_lean", &U::trunk_lean, "rad"},
      {"hip_stiffness_swing", &U::hip_stiffness_swing, "Nm/rad"},
      {"hip_damping_swing", &U::hip_damping_swing, "Nm s/rad"},
      {"hip_stiffness_stance", &U::hip_stiffness_stance, "Nm/rad"},
      {"hip_damping_stance", &U::hip_damping_stance, "Nm s/rad"},
      {"knee_stiffness_swing", &U::knee_stiffness_swing, "Nm/rad"},
      {"knee_damping_swing", &U::knee_damping_swing, "Nm s/rad"},
      {"knee_stiffness_stance", &U::knee_stiffness_stance, "Nm/rad"},
      {"knee_damping_stance", &U::knee_damping_stance, "Nm s/rad"},
      {"balance_stiffness", &U::balance_stiffness, "Nm/rad"},
      {"balance_damping", &U::balance_damping, "Nm s/rad"},
      {"balance_torque_max", &U::balance_torque_max, "Nm"},
      {"ankle_stiffness", &U::ankle_stiffness, "Nm/rad"},
      {"ankle_damping", &U::ankle_damping, "Nm s/rad"},
      {"phase_sensitivity", &U::phase_sensitivity, "rad/(N m s)"},
      {"felt_torque_cutoff", &U::felt_torque_cutoff, "Hz"},
      {"motor_noise", &U::motor_noise, "Nm"},
      {"motor_noise_time", &U::motor_noise_time, "s"},
      {"feedforward_scale", &U::feedforward_scale, "1"},
      {"adaptation_rate", &U::adaptation_rate, "1"},
      {"adaptation_retention", &U::adaptation_retention, "1"},
  }};
  return kFields;
}

GaitPattern gait_pattern(const UserProfile& user) {
  return GaitPattern::winter(user.hip_rom_scale, user.knee_rom_scale, user.hip_offset,
                             user.knee_offset, user.stance_fraction);
}

BodySegments body_segments(const UserProfile& user, double thigh_length, double shank_length) {
  const double m = user.mass, h = user.height;
  BodySegments s;
  const double hat_length = kHatLength * h;
  s.trunk.mass = kHatMass * m;
  s.trunk.com_along = kHatCom * hat_length;
  s.trunk.inertia_com = s.trunk.mass * std::pow(kHatGyration * hat_length, 2);
  // Thigh and shank: the user's segments coincide with the exo's links (the X2 is adjusted to
  // the user), so the fractions apply to the links' lengths.
  s.thigh.mass = kThighMass * m;
  s.thigh.com_along = kThighCom * thigh_length;
  s.thigh.inertia_com = s.thigh.mass * std::pow(kThighGyration * thigh_length, 2);
  model::SegmentInertia shank, foot;
  shank.mass = kShankMass * m;
  shank.com_along = kShankCom * shank_length;
  shank.inertia_com = shank.mass * std::pow(kShankGyration * shank_length, 2);
  foot.mass = kFootMass * m;
  foot.com_along = shank_length + kFootBelowAnkle * h;
  foot.com_normal = kFootAheadOfAnkle * h;
  foot.inertia_com = foot.mass * std::pow(kFootGyration * h, 2);
  s.shank = model::combine(shank, foot);
  return s;
}

}  // namespace exodyad::sim
