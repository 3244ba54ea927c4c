#include "can/bus.hpp"

namespace exodyad::can {

const char* to_string(BusState s) {
  switch (s) {
    case BusState::ErrorActive:
      return "error-active";
    case BusState::ErrorWarning:
      return "error-warning";
    case BusState::ErrorPassive:
      return "error-passive";
    case BusState::BusOff:
      return "bus-off";
  }
  return "unknown";
}

}  // namespace exodyad::can
