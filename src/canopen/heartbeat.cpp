#include "canopen/heartbeat.hpp"

#include <stdexcept>

namespace exodyad::canopen {

can::Frame heartbeat_frame(NodeId node, NmtState state) {
  return can::Frame::make(cob::kHeartbeat + checked_node_id(node, "heartbeat"),
                          {static_cast<std::uint8_t>(state)});
}

bool decode_heartbeat(const can::Frame& f, NodeId& node, NmtState& state) {
  if (f.extended || f.rtr || f.dlc < 1) return false;
  if (f.id <= cob::kHeartbeat || f.id > cob::kHeartbeat + kMaxNodeId) return false;
  if (!valid_nmt_state(f.data[0] & 0x7F)) return false;  // bit 7: toggle of node guarding
  node = static_cast<NodeId>(f.id - cob::kHeartbeat);
  state = static_cast<NmtState>(f.data[0] & 0x7F);
  return true;
}

bool HeartbeatProducer::poll(Time now, NmtState state, can::Frame& out) {
  if (period_ <= Duration::zero()) return false;
  if (!started_) {
    started_ = true;
    next_ = now;
  }
  if (now < next_) return false;
  next_ += period_;
  if (next_ <= now) next_ = now + period_;  // skip missed beats rather than burst
  out = heartbeat_frame(node_, state);
  return true;
}

void HeartbeatConsumer::watch(NodeId node, Duration timeout, Time now, bool start_now) {
  checked_node_id(node, "HeartbeatConsumer::watch");
  if (timeout <= Duration::zero())
    throw std::invalid_argument("HeartbeatConsumer::watch: timeout must be positive");
  Slot& s = slots_[node];
  s.active = true;
  s.timeout = timeout;
  s.lost = false;
  s.armed = start_now;
  s.last = now;
}

void HeartbeatConsumer::clear() { slots_ = {}; }

void HeartbeatConsumer::on_heartbeat(NodeId node, NmtState state, Time now, EventQueue& events) {
  if (!valid_node_id(node)) return;
  Slot& s = slots_[node];
  Event e;
  e.time = now;
  e.node = node;
  if (state == NmtState::BootUp) {
    e.kind = EventKind::BootUp;
    events.push(e);
  } else if (s.seen && state != s.state &&
             !(s.state == NmtState::BootUp && state == NmtState::PreOperational)) {
    // (boot-up then pre-operational is the normal start, not news)
    e.kind = EventKind::NmtStateChanged;
    e.value = static_cast<std::uint32_t>(state);
    events.push(e);
  }
  s.seen = true;
  s.state = state;
  if (!s.active) return;
  if (s.lost) {
    e.kind = EventKind::HeartbeatResumed;
    e.value = static_cast<std::uint32_t>(state);
    events.push(e);
  }
  s.lost = false;
  s.armed = true;
  s.last = now;
}

void HeartbeatConsumer::poll(Time now, EventQueue& events) {
  for (NodeId node = 1; node <= kMaxNodeId; ++node) {
    Slot& s = slots_[node];
    if (!s.active || !s.armed || s.lost) continue;
    if (now - s.last > s.timeout) {
      s.lost = true;
      Event e;
      e.time = now;
      e.kind = EventKind::HeartbeatLost;
      e.node = node;
      e.value = static_cast<std::uint32_t>(
          std::chrono::duration_cast<std::chrono::milliseconds>(now - s.last).count());
      events.push(e);
    }
  }
}

bool HeartbeatConsumer::any_lost() const {
  for (const Slot& s : slots_)
    if (s.active && s.lost) return true;
  return false;
}

}  // namespace exodyad::canopen
