#pragma once
// Gait state from the two foot force sensors (or treadmill force plates: same interface).
//
// Per leg: contact with hysteresis (on above contact_on, off below contact_off) and debounce
// (the condition must hold for on_debounce / off_debounce seconds), so that noise and the bounces
// of a landing foot neither toggle the contact nor count as extra heel strikes. A heel strike is
// a leg's contact turning on, at most once per heel_strike_refractory seconds per leg.
// Stance factor alpha (1 = left stance, 0 = right stance): its target is 1 in left single stance,
// 0 in right single stance, the left share of the load F_L / (F_L + F_R) in double stance (the
// load moves smoothly from the trailing to the leading leg), and the last target while flying;
// then first-order filtered.

#include <array>

#include "model/gait.hpp"

namespace exodyad::control {

struct GaitConfig {
  double contact_on = 100.0;   // force units of the sensors (CORC's threshold: 100 raw units)
  double contact_off = 60.0;   // < contact_on: hysteresis band
  double on_debounce = 0.005;  // s above contact_on before contact: two samples at 333 Hz,
                               // so a one-sample spike is no heel strike (0: the first sample)
  double off_debounce = 0.03;  // s below contact_off before the foot counts as lifted
  double heel_strike_refractory = 0.3;  // s; a stride lasts about 1-2.6 s (docs/hardware.md)
  // s; short, because the force share is smooth already, and a lagging stance factor blends the
  // wrong model into the estimate (30 ms made a closed-loop walking test unstable, 10 ms did not)
  double stance_factor_time_constant = 0.01;

  void validate() const;  // throws std::invalid_argument naming the field and the reason
};

class GaitEstimator {
 public:
  explicit GaitEstimator(const GaitConfig& config);
  void reset();
  // force[0] left, force[1] right. Non-finite forces are treated as "no change" for that leg.
  void step(const double (&force)[2], double dt, model::GaitState& out);

  bool in_contact(model::Leg leg) const { return legs_[index(leg)].in_contact; }

 private:
  struct LegState {
    bool in_contact = false;
    double above = 0.0;  // s above contact_on while not in contact
    double below = 0.0;  // s below contact_off while in contact
    double since_strike = 0.0;
  };
  static int index(model::Leg leg) { return leg == model::Leg::Left ? 0 : 1; }
  // Returns true on a heel strike.
  bool step_leg(LegState& leg, double force, double dt) const;

  GaitConfig config_;
  std::array<LegState, 2> legs_{};
  bool primed_ = false;
  double target_ = 0.5;
  double alpha_ = 0.5;
};

}  // namespace exodyad::control
