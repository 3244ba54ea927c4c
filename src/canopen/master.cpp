#include "canopen/master.hpp"

#include <stdexcept>
#include <string>

namespace exodyad::canopen {

Master::Master(can::Bus& bus, const MasterConfig& config)
    : bus_(bus),
      config_(config),
      nmt_(bus),
      sdo_(bus, config.sdo_timeout),
      sync_(config.sync_cob_id, config.sync_counter_overflow),
      producer_(checked_node_id(config.node_id, "Master"), config.heartbeat_period) {
  rx_by_cob_.fill(-1);
  rx_.reserve(kMaxPdos);
  tx_.reserve(kMaxPdos);
  // Frames that arrive while a blocking SDO transfer waits are not lost; they
  // carry the time of the last tick (start-up runs between ticks).
  sdo_.set_frame_handler([this](const can::Frame& f) { dispatch(f, last_now_); });
}

ReceivePdo& Master::add_receive_pdo(std::uint32_t cob_id, const PdoMapping& mapping) {
  if (cob_id > 0x7FF) throw std::invalid_argument("Master: receive PDO COB-ID above 0x7FF");
  if (rx_by_cob_[cob_id] >= 0)
    throw std::invalid_argument("Master: receive PDO COB-ID " + std::to_string(cob_id) +
                                " registered twice");
  if (rx_.size() == kMaxPdos) throw std::invalid_argument("Master: too many receive PDOs");
  auto p = std::make_unique<ReceivePdo>();
  p->cob_id = cob_id;
  p->mapping = mapping;
  rx_by_cob_[cob_id] = static_cast<std::int16_t>(rx_.size());
  rx_.push_back(std::move(p));
  return *rx_.back();
}

TransmitPdo& Master::add_transmit_pdo(std::uint32_t cob_id, const PdoMapping& mapping) {
  if (cob_id > 0x7FF) throw std::invalid_argument("Master: transmit PDO COB-ID above 0x7FF");
  for (const auto& t : tx_)
    if (t->cob_id == cob_id)
      throw std::invalid_argument("Master: transmit PDO COB-ID registered twice");
  if (tx_.size() == kMaxPdos) throw std::invalid_argument("Master: too many transmit PDOs");
  auto p = std::make_unique<TransmitPdo>();
  p->cob_id = cob_id;
  p->mapping = mapping;
  tx_.push_back(std::move(p));
  return *tx_.back();
}

void Master::watch_heartbeat(NodeId node, Duration timeout, Time now) {
  heartbeat_.watch(node, timeout, now, /*start_now=*/true);
}

bool Master::wait_for_boot_up(NodeId node, Duration timeout, std::uint32_t after_count) {
  checked_node_id(node, "Master::wait_for_boot_up");
  const auto deadline = can::Clock::now() + timeout;
  can::Frame f;
  while (boot_count_[node] <= after_count) {
    if (bus_.receive(f, deadline) != can::ReceiveStatus::Frame) return false;
    dispatch(f, last_now_);
  }
  return true;
}

can::SendStatus Master::send_sync(Time now) {
  last_now_ = now;
  ++sync_epoch_;
  return bus_.send(sync_.next());
}

can::SendStatus Master::send(const TransmitPdo& pdo) {
  can::Frame f;
  encode_pdo(pdo.cob_id, pdo.mapping, pdo.raw, f);
  return bus_.send(f);
}

std::size_t Master::process(Time now) {
  last_now_ = now;
  std::size_t n = 0;
  can::Frame f;
  while (bus_.try_receive(f) == can::ReceiveStatus::Frame) {
    dispatch(f, now);
    ++n;
  }
  return n;
}

bool Master::receive(can::Clock::time_point deadline, Time now) {
  last_now_ = now;
  can::Frame f;
  if (bus_.receive(f, deadline) != can::ReceiveStatus::Frame) return false;
  dispatch(f, now);
  return true;
}

void Master::dispatch(const can::Frame& f, Time now) {
  if (f.extended || f.id > 0x7FF) return;
  if (const std::int16_t i = rx_by_cob_[f.id]; i >= 0) {
    ReceivePdo& p = *rx_[static_cast<std::size_t>(i)];
    if (decode_pdo(p.mapping, f, p.raw)) {
      p.received = now;
      ++p.count;
      p.sync_epoch = sync_epoch_;
    } else {
      ++p.length_errors;
      Event e;
      e.time = now;
      e.kind = EventKind::PdoLengthError;
      e.value = p.cob_id;
      events_.push(e);
    }
    return;
  }
  NodeId node;
  NmtState state;
  if (decode_heartbeat(f, node, state)) {
    if (state == NmtState::BootUp) ++boot_count_[node];
    heartbeat_.on_heartbeat(node, state, now, events_);
    return;
  }
  Emergency em;
  if (decode_emcy(f, em)) {
    emcy_active_[em.node] = !em.is_reset();
    Event e;
    e.time = now;
    e.kind = em.is_reset() ? EventKind::EmergencyReset : EventKind::Emergency;
    e.node = em.node;
    e.code = em.code;
    e.error_register = em.error_register;
    e.vendor = em.vendor;
    events_.push(e);
  }
}

void Master::poll(Time now) {
  last_now_ = now;
  can::Frame f;
  if (producer_.poll(now, NmtState::Operational, f)) bus_.send(f);
  heartbeat_.poll(now, events_);
}

}  // namespace exodyad::canopen
