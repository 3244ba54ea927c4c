#pragma once
// The dyad's safety limits in SI: what a hardware description sets (hw/*.lua `limits`) and a
// protocol may only tighten (protocol{ limits = ... }). Both files write them with the same keys,
// in the units staff use (Nm, deg, deg/s, W, Nm/rad, Nms/rad, N/m, Ns/m, cm, J).
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "coupling/settings.hpp"
#include "script/schema.hpp"

namespace exodyad::script {

using model::Vec4;

// Per actuated joint [hip_L, knee_L, hip_R, knee_R], the same for both exoskeletons. Built-in
// values: docs/hardware.md, "Limits" (CORC's code defaults, not the lab's looser
// configured trips); a hardware description replaces them.
struct SafetyLimits {
  Vec4 motor_torque = Vec4::Constant(70);  // Nm, |commanded motor torque| (CORC's default trip)
  Vec4 velocity = Vec4::Constant(3.0);     // rad/s, |joint velocity| (CORC's default trip)
  Vec4 power = Vec4::Constant(95);         // W, |motor torque x velocity| (CORC's 95 W)
  Vec4 position_min = (Vec4() << coupling::deg(-40), 0, coupling::deg(-40), 0).finished();  // rad
  Vec4 position_max = Vec4::Constant(coupling::deg(120));                                   // rad
  // Coupling gains' ranges and the saturation of each desired tau_int (torque_limit_a/b: the
  // interaction_torque keys set both exos alike).
  coupling::CouplingLimits coupling;
};

// Which way a limit tightens: an Upper bound may only go down, a Lower bound only up.
enum class Bound : std::uint8_t { Upper, Lower };

struct LimitField {
  const char* path;  // key path under `limits`: "motor_torque.hip"
  const char* unit;  // as written in the files
  double to_si;      // file unit -> SI factor
  Bound bound;
  double min, max;  // sane range in the file's unit
  bool min_exclusive;
  double (*get)(const SafetyLimits&);  // SI
  void (*set)(SafetyLimits&, double);  // SI
  const char* doc;
};

// Every limit key, in documentation order.
std::span<const LimitField> limit_fields();

// The `limits` table: keys from limit_fields(); absent keys keep the value already in the
// struct (a protocol reads into a copy of the hardware's limits). defaults_doc: what the man
// page lists as the default ("hardware value" for protocols, the built-in value for hw files).
enum class LimitsDoc : std::uint8_t { Protocol, Hardware };
Schema<SafetyLimits> limits_schema(LimitsDoc doc);

// Why the limits are inconsistent (a range's min above its max, coupling::validate's reason),
// or nothing.
std::optional<std::string> validate(const SafetyLimits& limits);

// The protocol's limits `requested` (read over a copy of `hardware`) must not loosen any
// hardware limit: throws ScriptError(where, "limits.velocity.hip: 200 deg/s would loosen the
// hardware limit 172 deg/s (...); a protocol can only tighten limits").
void check_tightens(const SafetyLimits& hardware, const SafetyLimits& requested,
                    const std::string& where, const std::string& subject);

// "70 Nm", "-40 deg": a limit in its file unit.
std::string format_limit(const LimitField& f, const SafetyLimits& limits);

}  // namespace exodyad::script
