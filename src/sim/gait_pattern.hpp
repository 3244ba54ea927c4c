#pragma once
// A personal gait pattern: hip and knee flexion of one leg over that leg's gait cycle as smooth
// periodic functions, with their first two derivatives (the walker needs velocity and
// acceleration of its reference for the feedforward torques).
//
// The normative shape is a Fourier series fitted at construction to Winter's normal-speed
// sagittal angles (Winter 2009, "Biomechanics and Motor Control of Human Movement", as tabulated
// in docs/hardware.md, "Human reference data"). A user's pattern scales it about its mean (range of
// motion), shifts it (offset) and warps time so that toe-off falls at the user's stance fraction
// while heel strike stays at leg phase 0 (and the other leg's heel strike at 0.5).
#include <array>
#include <span>

#include "model/types.hpp"

namespace exodyad::sim {

// f(x) = a0 + sum_{k=1..H} a_k cos(2 pi k x) + b_k sin(2 pi k x), x in cycles (period 1).
class FourierSeries {
 public:
  static constexpr int kMaxHarmonics = 8;

  FourierSeries() = default;
  // Least-squares fit to samples at x_n = n / N, n = 0..N-1 (for uniform samples the truncated
  // discrete Fourier transform is the least-squares fit). Needs 1 <= harmonics < N / 2 and
  // harmonics <= kMaxHarmonics; throws std::invalid_argument otherwise.
  static FourierSeries fit_uniform(std::span<const double> samples, int harmonics);

  int harmonics() const { return harmonics_; }
  double mean() const { return a0_; }
  double value(double x) const;
  // f, df/dx and d2f/dx2 at x.
  void evaluate(double x, double& f, double& df, double& ddf) const;
  // scale * (f - mean) + mean + offset: the same shape with a scaled range, shifted.
  FourierSeries scaled_about_mean(double scale, double offset) const;
  // f(x - lag): the same curve later by `lag` cycles.
  FourierSeries delayed(double lag) const;

 private:
  int harmonics_ = 0;
  double a0_ = 0;
  std::array<double, kMaxHarmonics> a_{}, b_{};
};

// Winter's table (approximate): 0, 10, ..., 90 % of the cycle, degrees. 100 % equals 0 %.
inline constexpr std::array<double, 10> kWinterHipDeg = {30, 27, 18, 8, 0, -8, -2, 15, 28, 32};
inline constexpr std::array<double, 10> kWinterKneeDeg = {3, 15, 16, 9, 5, 10, 38, 60, 48, 18};
// Toe-off in Winter's normal-speed data (stance about 60 % of the cycle).
inline constexpr double kWinterToeOff = 0.6;
// Harmonics fitted to Winter's 10 samples: the most a least-squares fit of 10 points supports
// with both sine and cosine terms (H < N / 2).
inline constexpr int kWinterHarmonics = 4;

struct LegReference {  // [hip, knee], rad, and derivatives w.r.t. the leg's phase (per cycle)
  model::Vec2 q = model::Vec2::Zero();
  model::Vec2 dq = model::Vec2::Zero();
  model::Vec2 ddq = model::Vec2::Zero();
};

class GaitPattern {
 public:
  // Smallest and largest stance fraction the time warp supports while staying monotonic.
  static constexpr double kMinStanceFraction = 0.56;
  static constexpr double kMaxStanceFraction = 0.75;

  GaitPattern() = default;
  // hip, knee: joint angles (rad) over the SOURCE cycle whose toe-off is at `source_toe_off`;
  // the pattern re-times them so that toe-off happens at `stance_fraction`.
  GaitPattern(const FourierSeries& hip, const FourierSeries& knee, double source_toe_off,
              double stance_fraction);
  // Winter's pattern scaled about its mean by the ROM scales, shifted by the offsets (rad).
  static GaitPattern winter(double hip_rom_scale, double knee_rom_scale, double hip_offset,
                            double knee_offset, double stance_fraction);

  // leg_phase in cycles (any real number; 0 = this leg's heel strike).
  void evaluate(double leg_phase, LegReference& out) const;
  const FourierSeries& hip() const { return hip_; }
  const FourierSeries& knee() const { return knee_; }
  double stance_fraction() const { return stance_fraction_; }
  // Source phase of leg phase x: x + warp * sin(2 pi x).
  double warp() const { return warp_; }

 private:
  FourierSeries hip_, knee_;
  double stance_fraction_ = kWinterToeOff;
  double warp_ = 0;
};

}  // namespace exodyad::sim
