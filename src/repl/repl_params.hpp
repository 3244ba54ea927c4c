#pragma once
// The REPL's parameter changes: `set hip.K 40` names one value of the coupling in the
// keys and units of the protocol language's joint{} and task{} constructors (exodyad-protocol(5)),
// and plan_change() turns it into a new coupling target, checked exactly as a protocol's trial is
// (check_coupling against the effective limits, then the coupling layer's own validate), plus
// the REPL's own rule: one change may move a value by at most a relative step (--max-step) of
// the value the users feel now (the coupling layer's applied gain, which ramps towards the
// target), or of its limit when that is 0; so a loop of changes cannot outrun the ramps. Pure
// computation: no Lua, no engine, so the rules are unit-tested alone.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "coupling/settings.hpp"
#include "script/limits.hpp"

namespace exodyad::script {

enum class ParamQuantity : std::uint8_t {
  kJointK,        // Nm/rad
  kJointC,        // Nms/rad
  kJointNeutral,  // deg (neutral_deg)
  kTaskK,         // N/m (Kx, Ky)
  kTaskC,         // Ns/m (Cx, Cy)
  kTaskNeutral,   // cm (neutral_cm.x, neutral_cm.y)
  kDirection,     // bidirectional, b_follows_a, a_follows_b
};

struct ParamKey {
  std::string text;  // as the user wrote it, canonical case: "hip.K", "left.knee.C", "Kx"
  ParamQuantity quantity = ParamQuantity::kJointK;
  std::array<bool, 4> joints{};  // joint quantities: [hip_L, knee_L, hip_R, knee_R] it sets
  int axis = 0;                  // task quantities: 0 = x (horizontal), 1 = y (vertical)
};

// "hip.K", "left.hip.K", "knee.neutral_deg", "K" (all four joints), "left.C", "Kx",
// "neutral_cm.y", "direction". Throws ScriptError("", "unknown parameter 'hip.k2'; did you mean
// 'hip.K'? (keys: help keys)").
ParamKey parse_param_key(std::string_view key);

// Every key set accepts, for `keys`, completion and the did-you-mean.
const std::vector<std::string>& param_key_names();
// One line per kind of key with its unit, for `keys` and --help.
std::vector<std::string> param_key_help();

struct ParamChange {
  coupling::CouplingSettings target;  // the whole new target (the current one, one value changed)
  std::string shown;                  // "hip.K 0 -> 40 Nm/rad (ramp 0.8 s)"
  double ramp_time = 0;               // s the coupling layer's ramps need to reach the target
  bool no_change = false;             // the value is already what was asked (nothing to apply)
};

struct ChangeRules {
  const SafetyLimits& limits;    // effective: the hardware's, tightened by a running protocol
  const SafetyLimits& hardware;  // to say whose limit a refusal quotes
  double max_step = 0.5;         // relative step allowed per change (0.5 = 50 %)
  // The gains applied now on the channel acting on A and on B (the engine's snapshot); absent:
  // the channels of the current target, as if its ramps had ended.
  std::optional<std::array<coupling::Gains, 2>> applied;
};

// Sets `key` to `value` (its unit as above; for kDirection, `choice` holds the text) on top of
// `current`. Throws ScriptError("", reason) when refused: not a finite number, a negative
// damping, an unknown direction (did you mean), a key of the other space, an asymmetric coupling
// (change those in the protocol), a limit (check_coupling's message), a step beyond
// rules.max_step from the applied value on either channel that carries the target.
ParamChange plan_change(const coupling::CouplingSettings& current, const ParamKey& key,
                        double value, const ChangeRules& rules);
ParamChange plan_direction(const coupling::CouplingSettings& current, std::string_view choice,
                           const ChangeRules& rules);

// s the coupling layer's ramps (from.ramp rates) need from the gains of `from` to those of `to`,
// per channel (the channel acting on A and the one acting on B), as its ramps move them.
double ramp_time(const coupling::CouplingSettings& from, const coupling::CouplingSettings& to);

// In therapists' units: "joint, bidirectional, K 40 Nm/rad, C 0 Nms/rad" (summarize()'s text).
std::string describe_coupling(const coupling::CouplingSettings& settings);

}  // namespace exodyad::script
