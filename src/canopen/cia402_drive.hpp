#pragma once
// The master's view of one CiA 402 drive: its state read from every
// statusword (table-driven, an unknown pattern is an error), the controlword
// that moves it toward a requested goal one transition at a time, a timeout
// per transition from configuration, and the rules that keep a person safe:
// nothing is enabled as a side effect, a fault clears the goal, enabling from
// Fault is refused until an explicit fault reset (a 0 -> 1 edge of bit 7).
//
// Tick path: on_statusword() when the TPDO arrives, controlword() before the
// RPDO is sent. No allocation.
#include <array>
#include <cstdint>

#include "canopen/cia402.hpp"
#include "canopen/types.hpp"

namespace exodyad::canopen {

class Cia402Timeouts {
 public:
  explicit Cia402Timeouts(Duration all = std::chrono::milliseconds(100)) {
    by_transition_.fill(all);
  }
  // Throws std::invalid_argument for a non-positive duration.
  Cia402Timeouts& set(Cia402Transition t, Duration d);
  Duration operator[](Cia402Transition t) const {
    return by_transition_[static_cast<std::size_t>(t)];
  }

 private:
  std::array<Duration, kCia402TransitionCount> by_transition_{};
};

enum class Cia402Goal : std::uint8_t {
  None,  // hold the present state
  SwitchOnDisabled,
  ReadyToSwitchOn,
  SwitchedOn,  // where initialization stops
  OperationEnabled,
  QuickStop,   // reached in quick stop active or switch on disabled
  FaultReset,  // Fault -> switch on disabled
};
const char* to_string(Cia402Goal g);

enum class Cia402Request : std::uint8_t {
  Accepted,
  AlreadyThere,
  RefusedFault,         // in Fault or fault reaction: reset first (FaultReset)
  RefusedUnknownState,  // no valid statusword yet, or the last one was unknown
};
const char* to_string(Cia402Request r);

class Cia402Drive {
 public:
  Cia402Drive(NodeId node, EventQueue& events, const Cia402Timeouts& timeouts = Cia402Timeouts{});

  NodeId node() const { return node_; }
  // Every statusword received; raises DriveStateChanged, DriveFault,
  // DriveUnknownStatusword, DriveUnexpectedState, DriveTargetReached.
  void on_statusword(std::uint16_t statusword, Time now);
  Cia402Request request(Cia402Goal goal, Time now);
  // The controlword to send now; raises DriveTransitionTimeout when the
  // transition in progress has taken longer than its configured time.
  std::uint16_t controlword(Time now);

  Cia402State state() const { return state_; }
  std::uint16_t statusword() const { return statusword_; }
  bool has_statusword() const { return has_statusword_; }
  Cia402Goal goal() const { return goal_; }
  bool operation_enabled() const { return state_ == Cia402State::OperationEnabled; }
  bool faulted() const {
    return state_ == Cia402State::Fault || state_ == Cia402State::FaultReactionActive;
  }
  bool warning() const { return statusword_ & cia402::kSwWarning; }

 private:
  void emit(EventKind kind, Time now, std::uint32_t value);
  void clear_goal() {
    goal_ = Cia402Goal::None;
    pending_ = Cia402Transition::None;
  }
  bool reached(Cia402Goal g) const;

  NodeId node_;
  EventQueue& events_;
  Cia402Timeouts timeouts_;
  Cia402State state_ = Cia402State::Unknown;
  std::uint16_t statusword_ = 0;
  bool has_statusword_ = false;
  Cia402Goal goal_ = Cia402Goal::None;
  Cia402Transition pending_ = Cia402Transition::None;
  Time pending_since_{};
  bool reset_low_sent_ = false;
};

}  // namespace exodyad::canopen
