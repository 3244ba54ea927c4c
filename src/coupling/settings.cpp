#include "coupling/settings.hpp"

#include <cmath>
#include <sstream>

#include "model/names.hpp"

namespace exodyad::coupling {

const char* to_string(Space space) {
  switch (space) {
    case Space::None:
      return "none";
    case Space::Joint:
      return "joint";
    case Space::Task:
      return "task";
  }
  return "?";
}

const char* to_string(Direction direction) {
  switch (direction) {
    case Direction::Bidirectional:
      return "bidirectional";
    case Direction::BFollowsA:
      return "B follows A";
    case Direction::AFollowsB:
      return "A follows B";
    case Direction::Asymmetric:
      return "asymmetric";
  }
  return "?";
}

namespace {

using Reason = std::optional<std::string>;

// "gains.joint.K (left hip) = 120 Nm/rad is outside [0, 100] Nm/rad"
struct Field {
  std::string name;
  const char* unit;
  bool angle = false;  // also print degrees
};

std::string describe(const Field& f, double value) {
  std::ostringstream s;
  s << f.name << " = " << value << ' ' << f.unit;
  if (f.angle) s << " (" << value * 180.0 / std::numbers::pi << " deg)";
  return s.str();
}

Reason outside(const Field& f, double value, double lo, double hi, const char* why = nullptr) {
  std::ostringstream s;
  s << describe(f, value) << " is outside [" << lo << ", " << hi << "] " << f.unit;
  if (why) s << ": " << why;
  return s.str();
}

Reason check_finite(const Field& f, double value) {
  if (std::isfinite(value)) return std::nullopt;
  return describe(f, value) + " is not a finite number";
}

// A value with a cooperative range [lo, hi] and a wider competitive range [lo_c, hi_c].
Reason check_range(const Field& f, double value, double lo, double hi, double lo_c, double hi_c,
                   bool competitive) {
  if (auto r = check_finite(f, value)) return r;
  if (value >= lo && value <= hi) return std::nullopt;
  if (value >= lo_c && value <= hi_c) {
    if (competitive) return std::nullopt;
    return outside(f, value, lo, hi,
                   "beyond the cooperative range this is a competitive setting; enable "
                   "competitive settings to use it (it then runs through the energy tank)");
  }
  return competitive ? outside(f, value, lo_c, hi_c, "competitive range")
                     : outside(f, value, lo, hi);
}

Reason check_positive(const Field& f, double value) {
  if (auto r = check_finite(f, value)) return r;
  if (value > 0) return std::nullopt;
  return describe(f, value) + " must be > 0";
}

Reason check_nonnegative(const Field& f, double value) {
  if (auto r = check_finite(f, value)) return r;
  if (value >= 0) return std::nullopt;
  return describe(f, value) + " must be >= 0";
}

std::string indexed(const std::string& base, const char* part) { return base + " (" + part + ")"; }

Reason check_gains(const std::string& name, const Gains& g, const CouplingLimits& lim,
                   bool competitive) {
  static constexpr const char* kAxes[2] = {"x", "y"};
  for (int j = 0; j < 4; ++j) {
    const char* jn = model::joint_text(j);
    if (auto r =
            check_range({indexed(name + ".joint.K", jn), "Nm/rad"}, g.joint.K[j], 0,
                        lim.joint_k_max, lim.joint_k_min_competitive, lim.joint_k_max, competitive))
      return r;
    if (auto r = check_range({indexed(name + ".joint.C", jn), "Nm s/rad"}, g.joint.C[j], 0,
                             lim.joint_c_max, 0, lim.joint_c_max, competitive))
      return r;
    if (auto r = check_range({indexed(name + ".joint.q0", jn), "rad", true}, g.joint.q0[j],
                             -lim.joint_q0_max, lim.joint_q0_max, -lim.joint_q0_max_competitive,
                             lim.joint_q0_max_competitive, competitive))
      return r;
  }
  for (int i = 0; i < 2; ++i) {
    if (auto r =
            check_range({indexed(name + ".task.K", kAxes[i]), "N/m"}, g.task.K[i], 0,
                        lim.task_k_max, lim.task_k_min_competitive, lim.task_k_max, competitive))
      return r;
    if (auto r = check_range({indexed(name + ".task.C", kAxes[i]), "N s/m"}, g.task.C[i], 0,
                             lim.task_c_max, 0, lim.task_c_max, competitive))
      return r;
    if (auto r = check_range({indexed(name + ".task.r0", kAxes[i]), "m"}, g.task.r0[i],
                             -lim.task_r0_max, lim.task_r0_max, -lim.task_r0_max_competitive,
                             lim.task_r0_max_competitive, competitive))
      return r;
  }
  return std::nullopt;
}

}  // namespace

std::optional<std::string> validate(const CouplingLimits& lim) {
  const std::pair<const char*, double> positive[] = {
      {"limits.joint_k_max", lim.joint_k_max},   {"limits.joint_c_max", lim.joint_c_max},
      {"limits.joint_q0_max", lim.joint_q0_max}, {"limits.task_k_max", lim.task_k_max},
      {"limits.task_c_max", lim.task_c_max},     {"limits.task_r0_max", lim.task_r0_max},
  };
  for (const auto& [name, v] : positive)
    if (auto r = check_positive({name, ""}, v)) return r;
  if (auto r =
          check_finite({"limits.joint_k_min_competitive", "Nm/rad"}, lim.joint_k_min_competitive))
    return r;
  if (auto r = check_finite({"limits.task_k_min_competitive", "N/m"}, lim.task_k_min_competitive))
    return r;
  if (lim.joint_k_min_competitive > 0 || lim.task_k_min_competitive > 0)
    return std::string("limits: the competitive minimum stiffness must be <= 0");
  if (!(lim.joint_q0_max_competitive >= lim.joint_q0_max) ||
      !(lim.task_r0_max_competitive >= lim.task_r0_max))
    return std::string("limits: the competitive neutral ranges must contain the cooperative ones");
  // May be +inf: an unbounded tank, which is no tank (tests show what the tank prevents).
  if (!(lim.tank_capacity_max >= 0))
    return describe({"limits.tank_capacity_max", "J"}, lim.tank_capacity_max) + " must be >= 0";
  if (auto r = check_nonnegative({"limits.fade_time_max", "s"}, lim.fade_time_max)) return r;
  for (int i = 0; i < 5; ++i) {
    if (auto r = check_positive({"limits.torque_limit_a[" + std::to_string(i) + "]", "Nm"},
                                lim.torque_limit_a[i]))
      return r;
    if (auto r = check_positive({"limits.torque_limit_b[" + std::to_string(i) + "]", "Nm"},
                                lim.torque_limit_b[i]))
      return r;
  }
  return std::nullopt;
}

std::optional<std::string> validate(const CouplingSettings& s, const CouplingLimits& lim) {
  if (static_cast<unsigned>(s.space) > static_cast<unsigned>(Space::Task))
    return std::string("space: unknown value ") + std::to_string(static_cast<int>(s.space));
  if (static_cast<unsigned>(s.direction) > static_cast<unsigned>(Direction::Asymmetric))
    return std::string("direction: unknown value ") + std::to_string(static_cast<int>(s.direction));
  const bool comp = s.competitive_enabled;
  if (auto r = check_gains("gains", s.gains, lim, comp)) return r;
  if (auto r = check_gains("gains_b", s.gains_b, lim, comp)) return r;

  const RampRates& rr = s.ramp;
  const std::pair<Field, double> rates[] = {
      {{"ramp.joint_k", "Nm/rad/s"}, rr.joint_k},
      {{"ramp.joint_c", "Nm s/rad/s"}, rr.joint_c},
      {{"ramp.joint_q0", "rad/s"}, rr.joint_q0},
      {{"ramp.task_k", "N/m/s"}, rr.task_k},
      {{"ramp.task_c", "N s/m/s"}, rr.task_c},
      {{"ramp.task_r0", "m/s"}, rr.task_r0},
      {{"max_torque_rate", "Nm/s"}, s.max_torque_rate},
  };
  for (const auto& [field, v] : rates)
    if (auto r = check_positive(field, v)) return r;

  const Field fade{"task_fade_time", "s"};
  if (auto r = check_nonnegative(fade, s.task_fade_time)) return r;
  if (s.task_fade_time > lim.fade_time_max)
    return outside(fade, s.task_fade_time, 0, lim.fade_time_max);

  const PassivitySettings& p = s.passivity;
  if (auto r = check_nonnegative({"passivity.threshold", "J"}, p.threshold)) return r;
  if (auto r = check_nonnegative({"passivity.max_damping_joint", "Nm s/rad"}, p.max_damping_joint))
    return r;
  if (auto r = check_nonnegative({"passivity.max_damping_task", "N s/m"}, p.max_damping_task))
    return r;

  // NaN fails every comparison below; an infinite capacity passes only if the limits allow it.
  const Field cap{"tank.capacity", "J"};
  if (!(s.tank.capacity >= 0 && s.tank.capacity <= lim.tank_capacity_max))
    return outside(cap, s.tank.capacity, 0, lim.tank_capacity_max);
  if (!(s.tank.initial >= 0 && s.tank.initial <= s.tank.capacity))
    return outside({"tank.initial", "J"}, s.tank.initial, 0, s.tank.capacity,
                   "the initial level must lie between empty and the capacity");
  return std::nullopt;
}

}  // namespace exodyad::coupling
