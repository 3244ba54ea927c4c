#include "repl/repl_params.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "script/coupling_spec.hpp"
#include "script/errors.hpp"
#include "script/suggest.hpp"

namespace exodyad::script {
namespace {

using coupling::CouplingSettings;
using coupling::Direction;
using coupling::Space;
constexpr double kDeg = std::numbers::pi / 180.0;

const char* const kSide[2] = {"left", "right"};
const char* const kPart[2] = {"hip", "knee"};
const char* const kJointQuantity[3] = {"K", "C", "neutral_deg"};
const char* const kTaskKeys[6] = {"Kx", "Ky", "Cx", "Cy", "neutral_cm.x", "neutral_cm.y"};
const std::vector<std::string> kDirectionChoices = {"bidirectional", "b_follows_a", "a_follows_b"};

[[noreturn]] void refuse(const std::string& reason) { throw ScriptError("", reason); }

std::string num(double v) {
  // Values as therapists write them: no binary noise from the SI round trip.
  const double r = std::round(v * 1e9) / 1e9;
  return detail::format_number(r == 0 ? 0.0 : r);
}

bool joint_quantity(ParamQuantity q) {
  return q == ParamQuantity::kJointK || q == ParamQuantity::kJointC ||
         q == ParamQuantity::kJointNeutral;
}

const char* unit_of(ParamQuantity q) {
  switch (q) {
    case ParamQuantity::kJointK:
      return "Nm/rad";
    case ParamQuantity::kJointC:
      return "Nms/rad";
    case ParamQuantity::kJointNeutral:
      return "deg";
    case ParamQuantity::kTaskK:
      return "N/m";
    case ParamQuantity::kTaskC:
      return "Ns/m";
    case ParamQuantity::kTaskNeutral:
      return "cm";
    case ParamQuantity::kDirection:
      return "";
  }
  return "";
}

// The value in the key's unit, read from and written to SI gains.
double read(const coupling::Gains& g, ParamQuantity q, int index) {
  switch (q) {
    case ParamQuantity::kJointK:
      return g.joint.K[index];
    case ParamQuantity::kJointC:
      return g.joint.C[index];
    case ParamQuantity::kJointNeutral:
      return g.joint.q0[index] / kDeg;
    case ParamQuantity::kTaskK:
      return g.task.K[index];
    case ParamQuantity::kTaskC:
      return g.task.C[index];
    case ParamQuantity::kTaskNeutral:
      return g.task.r0[index] * 100;
    case ParamQuantity::kDirection:
      break;
  }
  return 0;
}
void write(coupling::Gains& g, ParamQuantity q, int index, double v) {
  switch (q) {
    case ParamQuantity::kJointK:
      g.joint.K[index] = v;
      break;
    case ParamQuantity::kJointC:
      g.joint.C[index] = v;
      break;
    case ParamQuantity::kJointNeutral:
      g.joint.q0[index] = v * kDeg;
      break;
    case ParamQuantity::kTaskK:
      g.task.K[index] = v;
      break;
    case ParamQuantity::kTaskC:
      g.task.C[index] = v;
      break;
    case ParamQuantity::kTaskNeutral:
      g.task.r0[index] = v / 100;
      break;
    case ParamQuantity::kDirection:
      break;
  }
}

// The limit a step from 0 is measured against, in the key's unit.
double step_reference_limit(ParamQuantity q, const coupling::CouplingLimits& l) {
  switch (q) {
    case ParamQuantity::kJointK:
      return l.joint_k_max;
    case ParamQuantity::kJointC:
      return l.joint_c_max;
    case ParamQuantity::kJointNeutral:
      return l.joint_q0_max / kDeg;
    case ParamQuantity::kTaskK:
      return l.task_k_max;
    case ParamQuantity::kTaskC:
      return l.task_c_max;
    case ParamQuantity::kTaskNeutral:
      return l.task_r0_max * 100;
    case ParamQuantity::kDirection:
      break;
  }
  return 1;
}

// Gains of the channel acting on user 0 (A) or 1 (B).
coupling::Gains channel(const CouplingSettings& s, int user) {
  if (s.space == Space::None) return {};
  switch (s.direction) {
    case Direction::Bidirectional:
      return s.gains;
    case Direction::BFollowsA:
      return user == 1 ? s.gains : coupling::Gains{};
    case Direction::AFollowsB:
      return user == 0 ? s.gains : coupling::Gains{};
    case Direction::Asymmetric:
      return user == 0 ? s.gains : s.gains_b;
  }
  return {};
}

// The gains the users feel now, per channel.
std::array<coupling::Gains, 2> applied_of(const CouplingSettings& current,
                                          const ChangeRules& rules) {
  if (rules.applied) return *rules.applied;
  return {channel(current, 0), channel(current, 1)};
}

// The step rule for one value of one channel: from `felt` (applied now) to `value`. The reason
// after "... is ", or nothing when the step is allowed.
std::optional<std::string> step_refusal(ParamQuantity q, double felt, double value,
                                        const ChangeRules& rules) {
  const bool from_zero = felt == 0;
  const double ref = from_zero ? step_reference_limit(q, rules.limits.coupling) : std::abs(felt);
  const double step = std::abs(value - felt) / ref;
  if (step <= rules.max_step * (1 + 1e-9)) return std::nullopt;
  return "a step of " + num(std::round(step * 1000) / 10) + " % of " +
         (from_zero ? "the limit " + num(ref) + " " + unit_of(q) +
                          " (from 0, steps are relative to the limit)"
                    : std::string("its applied value"));
}

std::string max_step_text(const ChangeRules& rules) {
  return "; at most " + num(rules.max_step * 100) + " % per change (--max-step " +
         num(rules.max_step) + "): change it in smaller steps";
}

// Whether the target's gains act on user 0 (A) or 1 (B) in this direction.
bool carries(Direction d, int user) {
  switch (d) {
    case Direction::BFollowsA:
      return user == 1;
    case Direction::AFollowsB:
      return user == 0;
    case Direction::Bidirectional:
    case Direction::Asymmetric:
      break;
  }
  return true;
}

double channel_ramp(const coupling::Gains& a, const coupling::Gains& b,
                    const coupling::RampRates& r) {
  double t = 0;
  const auto take = [&](double from, double to, double rate) {
    if (rate > 0) t = std::max(t, std::abs(to - from) / rate);
  };
  for (int j = 0; j < 4; ++j) {
    take(a.joint.K[j], b.joint.K[j], r.joint_k);
    take(a.joint.C[j], b.joint.C[j], r.joint_c);
    take(a.joint.q0[j], b.joint.q0[j], r.joint_q0);
  }
  for (int i = 0; i < 2; ++i) {
    take(a.task.K[i], b.task.K[i], r.task_k);
    take(a.task.C[i], b.task.C[i], r.task_c);
    take(a.task.r0[i], b.task.r0[i], r.task_r0);
  }
  return t;
}

std::string joint_key(int side, int part, int quantity) {
  return std::string(kSide[side]) + "." + kPart[part] + "." + kJointQuantity[quantity];
}

// A CouplingSpec of `s` whose every value names the key that set it: the changed key for the
// components it changed, the full per-joint key for the others.
CouplingSpec spec_of(const CouplingSettings& s, const ParamKey* changed) {
  CouplingSpec spec;
  spec.space = s.space;
  spec.direction = s.direction;
  spec.direction_given = true;
  spec.competitive = s.competitive_enabled;
  spec.gains = s.gains;
  spec.gains_b = s.gains_b;
  spec.constructor = s.space == Space::Task ? "task{}" : "joint{}";
  const auto name = [&](ParamQuantity q, int index, const std::string& full) {
    if (changed && changed->quantity == q) {
      const bool hit = joint_quantity(q) ? changed->joints[index] : changed->axis == index;
      if (hit) return changed->text;
    }
    return full;
  };
  for (int j = 0; j < 4; ++j) {
    spec.source.K[j] = name(ParamQuantity::kJointK, j, joint_key(j / 2, j % 2, 0));
    spec.source.C[j] = name(ParamQuantity::kJointC, j, joint_key(j / 2, j % 2, 1));
    spec.source.neutral[j] = name(ParamQuantity::kJointNeutral, j, joint_key(j / 2, j % 2, 2));
  }
  for (int i = 0; i < 2; ++i) {
    spec.source.task_K[i] = name(ParamQuantity::kTaskK, i, kTaskKeys[i]);
    spec.source.task_C[i] = name(ParamQuantity::kTaskC, i, kTaskKeys[2 + i]);
    spec.source.task_neutral[i] = name(ParamQuantity::kTaskNeutral, i, kTaskKeys[4 + i]);
  }
  return spec;
}

// The protocol's checks (check_coupling: the limits, in its words), then the coupling layer's.
void check_limits(const CouplingSettings& t, const ParamKey* changed, const ChangeRules& rules) {
  const ReadContext ctx{nullptr, "", ""};
  (void)check_coupling(spec_of(t, changed), rules.limits, rules.hardware, ctx, "coupling");
  if (auto reason = coupling::validate(t, rules.limits.coupling)) refuse(*reason);
}

std::string ramp_text(double seconds) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "(ramp %.1f s)", seconds);
  return buf;
}

}  // namespace

const std::vector<std::string>& param_key_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (int q = 0; q < 3; ++q) {
      n.emplace_back(kJointQuantity[q]);
      for (int part = 0; part < 2; ++part)
        n.push_back(std::string(kPart[part]) + "." + kJointQuantity[q]);
      for (int side = 0; side < 2; ++side) {
        n.push_back(std::string(kSide[side]) + "." + kJointQuantity[q]);
        for (int part = 0; part < 2; ++part) n.push_back(joint_key(side, part, q));
      }
    }
    for (const char* k : kTaskKeys) n.emplace_back(k);
    n.emplace_back("direction");
    return n;
  }();
  return names;
}

std::vector<std::string> param_key_help() {
  return {
      "[left.|right.][hip.|knee.]K            joint stiffness, Nm/rad (bare: all)",
      "[left.|right.][hip.|knee.]C            joint damping, Nms/rad",
      "[left.|right.][hip.|knee.]neutral_deg  neutral angle of q_A - q_B, deg",
      "Kx, Ky                                 task stiffness (swing ankles), N/m",
      "Cx, Cy                                 task damping, Ns/m",
      "neutral_cm.x, neutral_cm.y             task neutral of r_A - r_B, cm",
      "direction                              bidirectional|b_follows_a|a_follows_b",
  };
}

ParamKey parse_param_key(std::string_view text) {
  ParamKey key;
  key.text = std::string(text);
  if (text == "direction") {
    key.quantity = ParamQuantity::kDirection;
    return key;
  }
  for (int i = 0; i < 6; ++i) {
    if (text != kTaskKeys[i]) continue;
    key.quantity = i < 2   ? ParamQuantity::kTaskK
                   : i < 4 ? ParamQuantity::kTaskC
                           : ParamQuantity::kTaskNeutral;
    key.axis = i % 2;
    return key;
  }
  // [side.][part.]quantity
  std::string_view rest = text;
  int side = -1, part = -1;
  const auto take = [&rest](const char* word) {
    const std::string w = std::string(word) + ".";
    if (rest.substr(0, w.size()) != w) return false;
    rest.remove_prefix(w.size());
    return true;
  };
  for (int s = 0; s < 2 && side < 0; ++s)
    if (take(kSide[s])) side = s;
  for (int p = 0; p < 2 && part < 0; ++p)
    if (take(kPart[p])) part = p;
  for (int q = 0; q < 3; ++q) {
    if (rest != kJointQuantity[q]) continue;
    key.quantity = q == 0   ? ParamQuantity::kJointK
                   : q == 1 ? ParamQuantity::kJointC
                            : ParamQuantity::kJointNeutral;
    for (int j = 0; j < 4; ++j)
      key.joints[j] = (side < 0 || side == j / 2) && (part < 0 || part == j % 2);
    return key;
  }
  std::string msg = "unknown parameter '" + std::string(text) + "'";
  if (auto hint = closest(text, param_key_names())) msg += "; did you mean '" + *hint + "'?";
  refuse(msg + " ('keys' lists them)");
}

double ramp_time(const CouplingSettings& from, const CouplingSettings& to) {
  double t = 0;
  const bool space_change =
      from.space != Space::None && to.space != Space::None && from.space != to.space;
  for (int user = 0; user < 2; ++user) {
    const coupling::Gains a = channel(from, user), b = channel(to, user);
    // A change of space ramps the old coupling out to zero first, then the new one in.
    const double u = space_change ? channel_ramp(a, {}, to.ramp) + channel_ramp({}, b, to.ramp)
                                  : channel_ramp(a, b, to.ramp);
    t = std::max(t, u);
  }
  return t;
}

ParamChange plan_change(const CouplingSettings& current, const ParamKey& key, double value,
                        const ChangeRules& rules) {
  if (key.quantity == ParamQuantity::kDirection)
    refuse("direction takes a word: set direction b_follows_a");
  const std::string unit = unit_of(key.quantity);
  if (current.direction == Direction::Asymmetric && current.space != Space::None)
    refuse(
        "the coupling is asymmetric (a different channel on each user): change it in the "
        "protocol; the REPL changes bidirectional and one-way couplings");
  const bool joint = joint_quantity(key.quantity);
  if (current.space == Space::Task && joint)
    refuse(key.text +
           " is a joint-space value but the coupling is in task space (task{}): "
           "the space changes with a protocol's trial, not in the REPL");
  if (current.space == Space::Joint && !joint)
    refuse(key.text +
           " is a task-space value but the coupling is in joint space (joint{}): "
           "the space changes with a protocol's trial, not in the REPL");
  if (!std::isfinite(value)) refuse(key.text + ": " + num(value) + " is not a finite number");
  if ((key.quantity == ParamQuantity::kJointC || key.quantity == ParamQuantity::kTaskC) &&
      value < 0)
    refuse(key.text + ": " + num(value) + " " + unit + " is negative: a damping is >= 0");

  ParamChange out;
  out.target = current;
  if (out.target.space == Space::None) {
    out.target.space = joint ? Space::Joint : Space::Task;
    out.target.gains = {};  // none() carries no gains; a new coupling starts from zero
    out.target.gains_b = {};
  }
  const coupling::Gains before = out.target.gains;
  std::vector<double> old_values;
  std::vector<int> changed;
  const int n = joint ? 4 : 2;
  for (int i = 0; i < n; ++i) {
    if (joint ? !key.joints[i] : key.axis != i) continue;
    const double old = read(before, key.quantity, i);
    if (std::find(old_values.begin(), old_values.end(), old) == old_values.end())
      old_values.push_back(old);
    if (old == value) continue;
    changed.push_back(i);
    write(out.target.gains, key.quantity, i, value);
  }
  std::string old_text;
  for (double v : old_values) {
    if (!old_text.empty()) old_text += '/';
    old_text += num(v);
  }
  if (changed.empty()) {
    out.target = current;
    out.no_change = true;
    out.shown = key.text + " is already " + num(value) + " " + unit + " (nothing to change)";
    return out;
  }
  // The protocol's limits first (the reason a therapist must hear), then the REPL's own rule: a
  // bounded relative step per change, so a typo (400 for 40) or a sudden jump never reaches the
  // users even within the limits.
  check_limits(out.target, &key, rules);
  const std::array<coupling::Gains, 2> now = applied_of(current, rules);
  for (int i : changed)
    for (int user = 0; user < 2; ++user) {
      if (!carries(out.target.direction, user)) continue;
      const double felt = read(now[static_cast<std::size_t>(user)], key.quantity, i);
      const std::optional<std::string> step = step_refusal(key.quantity, felt, value, rules);
      if (!step) continue;
      const double old = read(before, key.quantity, i);
      std::string why =
          key.text + " " + num(old) + " -> " + num(value) + " " + unit + " is " + *step;
      if (felt != old)
        why += "; applied on " + std::string(user == 0 ? "A" : "B") + " now: " + num(felt) + " " +
               unit + ", still ramping to " + num(old) + " (let the ramp end first)";
      refuse(why + max_step_text(rules));
    }
  out.ramp_time = ramp_time(current, out.target);
  out.shown =
      key.text + " " + old_text + " -> " + num(value) + " " + unit + " " + ramp_text(out.ramp_time);
  return out;
}

ParamChange plan_direction(const CouplingSettings& current, std::string_view choice,
                           const ChangeRules& rules) {
  const auto it = std::find(kDirectionChoices.begin(), kDirectionChoices.end(), choice);
  if (it == kDirectionChoices.end()) {
    std::string msg = "direction: unknown direction '" + std::string(choice) + "'";
    if (auto hint = closest(choice, kDirectionChoices)) msg += "; did you mean '" + *hint + "'?";
    refuse(msg + " (bidirectional, b_follows_a or a_follows_b)");
  }
  if (current.space == Space::None)
    refuse("direction: the coupling is none; set a gain first (e.g. set hip.K 20)");
  if (current.direction == Direction::Asymmetric)
    refuse(
        "the coupling is asymmetric (a different channel on each user): change it in the "
        "protocol; the REPL changes bidirectional and one-way couplings");
  const Direction d = *it == "b_follows_a"   ? Direction::BFollowsA
                      : *it == "a_follows_b" ? Direction::AFollowsB
                                             : Direction::Bidirectional;
  ParamChange out;
  out.target = current;
  const std::string old = kDirectionChoices[static_cast<int>(current.direction)];
  if (d == current.direction) {
    out.no_change = true;
    out.shown = "direction is already " + old + " (nothing to change)";
    return out;
  }
  out.target.direction = d;
  check_limits(out.target, nullptr, rules);
  // A channel that the new direction turns on takes the whole target at once: the step rule
  // holds there as for a set.
  const std::array<coupling::Gains, 2> now = applied_of(current, rules);
  const bool joint = current.space == Space::Joint;
  const ParamQuantity quantities[3] = {
      joint ? ParamQuantity::kJointK : ParamQuantity::kTaskK,
      joint ? ParamQuantity::kJointC : ParamQuantity::kTaskC,
      joint ? ParamQuantity::kJointNeutral : ParamQuantity::kTaskNeutral};
  for (int user = 0; user < 2; ++user) {
    if (!carries(d, user)) continue;
    for (int q = 0; q < 3; ++q)
      for (int i = 0; i < (joint ? 4 : 2); ++i) {
        const ParamQuantity quantity = quantities[q];
        const double felt = read(now[static_cast<std::size_t>(user)], quantity, i);
        const double value = read(current.gains, quantity, i);
        const std::optional<std::string> step = step_refusal(quantity, felt, value, rules);
        if (!step) continue;
        const std::string name =
            joint ? joint_key(i / 2, i % 2, q) : std::string(kTaskKeys[2 * q + i]);
        refuse("direction " + old + " -> " + std::string(*it) + " would take " + name + " on " +
               (user == 0 ? "A" : "B") + " from " + num(felt) + " to " + num(value) + " " +
               unit_of(quantity) + " at once, " + *step + max_step_text(rules) +
               " (or 'off' first)");
      }
  }
  out.ramp_time = ramp_time(current, out.target);
  out.shown = "direction " + old + " -> " + std::string(*it) + " " + ramp_text(out.ramp_time);
  return out;
}

std::string describe_coupling(const CouplingSettings& settings) {
  return summarize(spec_of(settings, nullptr));
}

}  // namespace exodyad::script
