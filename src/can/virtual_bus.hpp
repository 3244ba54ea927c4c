#pragma once
// An in-process CAN medium with any number of endpoints, for tests and the
// simulator. Like SocketCAN with loopback on, a frame sent by one endpoint is
// delivered to every other endpoint, never back to its sender.
//
// Two kinds of endpoint:
//  - open(): a queued endpoint; receive() blocks on its own bounded queue.
//    Thread-safe: endpoints may live in different threads.
//  - attach(sink): frames are handed to sink.on_frame() synchronously, in the
//    sending thread, before send() returns. The lockstep simulator uses this:
//    when the engine sends SYNC, every simulated node's answer is already in
//    the engine's queue when send() returns, so a tick needs no waiting and
//    the run is deterministic.
// Sending from inside on_frame() is allowed (that is how nodes answer).
// No allocation per frame after construction: queues are fixed rings.
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "can/bus.hpp"

namespace exodyad::can {

class FrameSink {
 public:
  virtual ~FrameSink() = default;
  virtual void on_frame(const Frame& frame) = 0;
};

class VirtualBus {
 public:
  explicit VirtualBus(std::string name, std::uint32_t bitrate = 1'000'000);
  ~VirtualBus();
  VirtualBus(const VirtualBus&) = delete;
  VirtualBus& operator=(const VirtualBus&) = delete;

  class Endpoint;

  // The endpoints refer to this bus: it must outlive them. Endpoints must not
  // be destroyed from inside a sink's on_frame().
  std::unique_ptr<Endpoint> open(std::size_t queue_capacity = 4096);
  std::unique_ptr<Endpoint> attach(FrameSink& sink);

  const std::string& name() const { return name_; }
  std::uint32_t bitrate() const { return bitrate_; }
  // Frames and bits (worst-case stuffing) carried since construction.
  std::uint64_t frames_carried() const;
  std::uint64_t bits_carried() const;

 private:
  friend class Endpoint;
  void deliver(const Endpoint* from, const Frame& frame);
  void detach(const Endpoint* ep);

  std::string name_;
  std::uint32_t bitrate_;
  // Recursive: a sink answering from on_frame() sends on the same thread.
  // Holding it for the whole delivery serialises the medium, as a real bus does.
  mutable std::recursive_mutex mutex_;
  std::vector<Endpoint*> endpoints_;
  std::uint64_t frames_carried_ = 0;
  std::uint64_t bits_carried_ = 0;
};

// One endpoint. Besides the Bus interface it lets tests and the simulator's
// fault injection force the fault-confinement state and count error frames.
class VirtualBus::Endpoint final : public Bus {
 public:
  ~Endpoint() override;
  std::string_view name() const override;
  SendStatus send(const Frame& frame) override;
  ReceiveStatus receive(Frame& out, Clock::time_point deadline) override;
  void set_filters(std::span<const Filter> filters) override;
  BusState state() const override;
  BusCounters counters() const override;

  // Fault injection: BusOff makes send() fail with SendStatus::BusOff and
  // stops reception until the state is set back.
  void inject_state(BusState state);

 private:
  friend class VirtualBus;
  Endpoint(VirtualBus& bus, std::size_t capacity, FrameSink* sink);
  bool accepts(const Frame& f) const;  // caller holds mutex_
  void enqueue(const Frame& f);        // from VirtualBus::deliver

  VirtualBus& bus_;
  FrameSink* sink_;
  mutable std::mutex mutex_;  // guards everything below
  std::condition_variable ready_;
  std::vector<Frame> ring_;
  std::size_t head_ = 0, size_ = 0;
  std::vector<Filter> filters_;
  BusState state_ = BusState::ErrorActive;
  BusCounters counters_;
};

}  // namespace exodyad::can
