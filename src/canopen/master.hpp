#pragma once
// The CANopen master on one bus: NMT, the blocking SDO client (start-up
// only), SYNC producer, its own heartbeat producer, heartbeat consumers per
// node, EMCY consumer, and the receive/transmit PDO tables the devices layer
// registers at configuration time. One event queue collects what happened.
//
// Tick path (no allocation):
//   master.process(now);        // leftovers of the last cycle count for that cycle
//   master.send_sync(now);      // SYNC; in lockstep the TPDOs are queued when it returns
//   master.process(now);        // lockstep: everything is there already; real time:
//                               // master.receive(deadline, now) until all arrived
//   ... received_this_cycle(pdo), read values, feed Cia402Drive::on_statusword ...
//   master.send(rpdo);          // TransmitPdo values set by the caller
//   master.poll(now);           // own heartbeat, consumer timeouts
//   drain master.events()       // a BootUp of a running node means it reset: a fault
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "can/bus.hpp"
#include "canopen/emcy.hpp"
#include "canopen/heartbeat.hpp"
#include "canopen/nmt.hpp"
#include "canopen/pdo.hpp"
#include "canopen/sdo_client.hpp"
#include "canopen/sync.hpp"
#include "canopen/types.hpp"

namespace exodyad::canopen {

struct MasterConfig {
  NodeId node_id = 80;                                         // CORC's master id (application.h)
  Duration heartbeat_period = std::chrono::milliseconds(100);  // 0: no heartbeat
  std::uint32_t sync_cob_id = cob::kSync;
  std::uint8_t sync_counter_overflow = 0;
  Duration sdo_timeout = std::chrono::milliseconds(100);
};

// A PDO the master receives (a node's TPDO).
struct ReceivePdo {
  std::uint32_t cob_id = 0;
  PdoMapping mapping;
  PdoValues raw{};
  Time received{};
  std::uint64_t count = 0;       // frames decoded
  std::uint64_t sync_epoch = 0;  // Master::sync_epoch() at the last reception
  std::uint64_t length_errors = 0;
  template <class T>
  T get(std::size_t i) const {
    return from_raw<T>(raw[i]);
  }
};

// A PDO the master sends (a node's RPDO).
struct TransmitPdo {
  std::uint32_t cob_id = 0;
  PdoMapping mapping;
  PdoValues raw{};
  template <class T>
  void set(std::size_t i, T v) {
    raw[i] = to_raw(v);
  }
};

class Master {
 public:
  static constexpr std::size_t kMaxPdos = 128;
  Master(can::Bus& bus, const MasterConfig& config = MasterConfig{});

  can::Bus& bus() { return bus_; }
  const MasterConfig& config() const { return config_; }
  NmtMaster& nmt() { return nmt_; }
  SdoClient& sdo() { return sdo_; }
  EventQueue& events() { return events_; }

  // ---- configuration time (allocates; references stay valid) ----
  // Throws std::invalid_argument for a COB-ID above 0x7FF or registered twice.
  ReceivePdo& add_receive_pdo(std::uint32_t cob_id, const PdoMapping& mapping);
  TransmitPdo& add_transmit_pdo(std::uint32_t cob_id, const PdoMapping& mapping);
  // Supervise a node's heartbeat; the timer runs from `now` (a node that
  // never speaks is lost too).
  void watch_heartbeat(NodeId node, Duration timeout, Time now);
  // Blocking, start-up only: wait (wall clock) for the boot-up of `node`
  // counted after `after_count` boot-ups; other frames are dispatched.
  bool wait_for_boot_up(NodeId node, Duration timeout, std::uint32_t after_count);
  std::uint32_t boot_count(NodeId node) const {
    return valid_node_id(node) ? boot_count_[node] : 0;
  }

  // ---- tick path ----
  can::SendStatus send_sync(Time now);
  can::SendStatus send(const TransmitPdo& pdo);
  // Drain the receive queue without blocking; returns frames dispatched.
  std::size_t process(Time now);
  // Real time: wait (wall clock) for one frame until `deadline` and dispatch
  // it; false on timeout or a bus that is down.
  bool receive(can::Clock::time_point deadline, Time now);
  void dispatch(const can::Frame& frame, Time now);
  void poll(Time now);

  std::uint64_t sync_epoch() const { return sync_epoch_; }
  bool received_this_cycle(const ReceivePdo& pdo) const {
    return pdo.count > 0 && pdo.sync_epoch == sync_epoch_;
  }
  const HeartbeatConsumer& heartbeats() const { return heartbeat_; }
  // Whether a node's EMCY error is active (no reset since).
  bool error_active(NodeId node) const { return valid_node_id(node) && emcy_active_[node]; }

 private:
  can::Bus& bus_;
  MasterConfig config_;
  NmtMaster nmt_;
  SdoClient sdo_;
  SyncProducer sync_;
  HeartbeatProducer producer_;
  HeartbeatConsumer heartbeat_;
  EventQueue events_;
  std::vector<std::unique_ptr<ReceivePdo>> rx_;
  std::vector<std::unique_ptr<TransmitPdo>> tx_;
  std::array<std::int16_t, 0x800> rx_by_cob_;
  std::array<bool, kMaxNodeId + 1> emcy_active_{};
  std::array<std::uint32_t, kMaxNodeId + 1> boot_count_{};
  std::uint64_t sync_epoch_ = 0;
  Time last_now_{};
};

}  // namespace exodyad::canopen
