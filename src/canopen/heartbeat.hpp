#pragma once
// Heartbeat (CiA 301 7.2.8.3.2.2): producer frames 0x700 + node [NMT state],
// boot-up = state 0x00; a consumer that supervises any number of producers
// with one timeout each; the 0x1016 consumer entry format.
#include <array>
#include <cstdint>

#include "can/frame.hpp"
#include "canopen/nmt.hpp"
#include "canopen/types.hpp"

namespace exodyad::canopen {

can::Frame heartbeat_frame(NodeId node, NmtState state);
// True for 0x701..0x77F, dlc >= 1, a known state byte.
bool decode_heartbeat(const can::Frame& f, NodeId& node, NmtState& state);

// 0x1016 sub n: producer node in bits 23..16, consumer time in ms in 15..0.
constexpr std::uint32_t heartbeat_consumer_entry(NodeId producer, std::uint16_t time_ms) {
  return (static_cast<std::uint32_t>(producer) << 16) | time_ms;
}

class HeartbeatProducer {
 public:
  HeartbeatProducer(NodeId node, Duration period) : node_(node), period_(period) {}
  // 0 disables. The next beat is due one period after `now`.
  void set_period(Duration period, Time now) {
    period_ = period;
    next_ = now + period;
    started_ = true;
  }
  Duration period() const { return period_; }
  void set_node(NodeId node) { node_ = node; }
  // True when a beat is due at `now`; fills `out`. The first poll without a
  // set_period() beats at once. Late calls skip missed beats rather than
  // bursting them.
  bool poll(Time now, NmtState state, can::Frame& out);

 private:
  NodeId node_;
  Duration period_;
  Time next_{};
  bool started_ = false;
};

// Supervises producers. Events go to the queue: HeartbeatLost once per loss,
// HeartbeatResumed when beats return, BootUp, NmtStateChanged.
class HeartbeatConsumer {
 public:
  // start_now = true: the timer runs from `now` even before the first beat (a
  // node that never speaks is lost too; what the master wants). false: CiA 301
  // behaviour, supervision starts with the first beat received.
  void watch(NodeId node, Duration timeout, Time now, bool start_now = true);
  void clear();

  // Record a beat (any node; unwatched nodes only update their NMT state).
  void on_heartbeat(NodeId node, NmtState state, Time now, EventQueue& events);
  void poll(Time now, EventQueue& events);

  bool lost(NodeId node) const { return valid_node_id(node) && slots_[node].lost; }
  bool any_lost() const;
  // Last NMT state seen from a node (BootUp if none).
  NmtState state(NodeId node) const {
    return valid_node_id(node) ? slots_[node].state : NmtState::BootUp;
  }
  bool seen(NodeId node) const { return valid_node_id(node) && slots_[node].seen; }

 private:
  struct Slot {
    bool active = false, armed = false, lost = false, seen = false;
    NmtState state = NmtState::BootUp;
    Duration timeout{};
    Time last{};
  };
  std::array<Slot, kMaxNodeId + 1> slots_{};
};

}  // namespace exodyad::canopen
