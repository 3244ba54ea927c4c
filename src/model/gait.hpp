#pragma once
// The gait-state vocabulary shared by control (which estimates it), coupling, engine, log and
// analysis.
#include <cstdint>

#include "model/types.hpp"

namespace exodyad::model {

enum class Contact : std::uint8_t { Flying, LeftStance, RightStance, DoubleStance };

const char* to_string(Contact contact);

struct GaitState {
  Contact contact = Contact::Flying;
  double stance_factor = 0.5;       // alpha in [0,1]: 1 = left stance, 0 = right stance (filtered)
  bool heel_strike = false;         // true on the tick a heel strike was detected
  Leg heel_strike_leg = Leg::Left;  // valid when heel_strike
};

}  // namespace exodyad::model
