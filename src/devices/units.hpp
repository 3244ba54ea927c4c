#pragma once
// Conversions between SI (anatomical; docs/architecture.md) and the X2's drive and sensor units,
// used by BOTH sides of the bus: devices decodes what the nodes send, the simulated nodes encode
// with the same functions, so the two cannot drift apart. Pure, no allocation, no state.
//
// Encoding rounds to the nearest unit (half away from zero) and saturates to the wire type; a
// non-finite value encodes as 0 (never as an arbitrary bit pattern on the bus).
#include <cmath>
#include <cstdint>
#include <limits>

#include "devices/x2_config.hpp"

namespace exodyad::devices {

namespace detail {
template <class Int>
inline Int saturate_round(double v) {
  if (!std::isfinite(v)) return 0;
  constexpr double lo = static_cast<double>(std::numeric_limits<Int>::min());
  constexpr double hi = static_cast<double>(std::numeric_limits<Int>::max());
  const double r = std::round(v);
  if (r <= lo) return std::numeric_limits<Int>::min();
  if (r >= hi) return std::numeric_limits<Int>::max();
  return static_cast<Int>(r);
}
}  // namespace detail

// Position actual (0x6064) <-> joint angle.
inline double counts_to_rad(std::int32_t counts, const DriveMapping& m) {
  return m.sign * (static_cast<double>(counts) - m.offset_counts) / m.counts_per_rad();
}
inline std::int32_t rad_to_counts(double angle, const DriveMapping& m) {
  return detail::saturate_round<std::int32_t>(m.sign * angle * m.counts_per_rad() +
                                              m.offset_counts);
}

// Velocity actual (0x606C, units of velocity_unit counts/s) <-> joint velocity.
inline double velocity_units_to_rad_s(std::int32_t units, const DriveMapping& m) {
  return m.sign * static_cast<double>(units) * m.velocity_unit / m.counts_per_rad();
}
inline std::int32_t rad_s_to_velocity_units(double velocity, const DriveMapping& m) {
  return detail::saturate_round<std::int32_t>(m.sign * velocity * m.counts_per_rad() /
                                              m.velocity_unit);
}

// Target torque (0x6071) and torque actual (0x6077), per mille of rated torque <-> joint torque.
inline double torque_units_to_nm(std::int16_t units, const DriveMapping& m) {
  return m.sign * static_cast<double>(units) * m.torque_unit();
}
inline std::int16_t nm_to_torque_units(double torque, const DriveMapping& m) {
  return detail::saturate_round<std::int16_t>(m.sign * torque / m.torque_unit());
}
// The drive's torque limit (0x6072, per mille of rated, unsigned) for a limit in Nm, rounded
// DOWN so the drive never allows more than asked.
inline std::uint16_t nm_to_torque_limit(double limit, const DriveMapping& m) {
  if (!std::isfinite(limit) || limit <= 0) return 0;
  const double u = std::floor(limit / m.torque_unit());
  return u >= 65535.0 ? std::uint16_t{65535} : static_cast<std::uint16_t>(u);
}

// Strain gauge raw value <-> torque with a calibration (the offset may be the zeroed one).
inline double strain_raw_to_nm(std::int32_t raw, double offset_raw, double scale) {
  return (static_cast<double>(raw) - offset_raw) * scale;
}
inline std::int32_t nm_to_strain_raw(double torque, double offset_raw, double scale) {
  return detail::saturate_round<std::int32_t>(torque / scale + offset_raw);
}
inline double strain_raw_to_nm(std::int32_t raw, const StrainGaugeCalibration& c) {
  return strain_raw_to_nm(raw, c.offset_raw, c.scale);
}
inline std::int32_t nm_to_strain_raw(double torque, const StrainGaugeCalibration& c) {
  return nm_to_strain_raw(torque, c.offset_raw, c.scale);
}

// Foot sensor raw value <-> force in sensor units.
inline double foot_raw_to_force(std::int32_t raw, const X2Config& c) {
  return (static_cast<double>(raw) - c.foot_offset_raw) * c.foot_scale;
}
inline std::int32_t force_to_foot_raw(double force, const X2Config& c) {
  return detail::saturate_round<std::int32_t>(force / c.foot_scale + c.foot_offset_raw);
}

}  // namespace exodyad::devices
