#include "can/virtual_bus.hpp"

#include <algorithm>
#include <stdexcept>

#include "can/bitload.hpp"

namespace exodyad::can {

VirtualBus::VirtualBus(std::string name, std::uint32_t bitrate)
    : name_(std::move(name)), bitrate_(bitrate) {
  if (bitrate_ == 0) throw std::invalid_argument("VirtualBus: bitrate must be positive");
  endpoints_.reserve(64);
}

VirtualBus::~VirtualBus() = default;

std::unique_ptr<VirtualBus::Endpoint> VirtualBus::open(std::size_t queue_capacity) {
  if (queue_capacity == 0)
    throw std::invalid_argument("VirtualBus::open: capacity must be positive");
  std::unique_ptr<Endpoint> ep(new Endpoint(*this, queue_capacity, nullptr));
  std::lock_guard lock(mutex_);
  endpoints_.push_back(ep.get());
  return ep;
}

std::unique_ptr<VirtualBus::Endpoint> VirtualBus::attach(FrameSink& sink) {
  std::unique_ptr<Endpoint> ep(new Endpoint(*this, 0, &sink));
  std::lock_guard lock(mutex_);
  endpoints_.push_back(ep.get());
  return ep;
}

std::uint64_t VirtualBus::frames_carried() const {
  std::lock_guard lock(mutex_);
  return frames_carried_;
}

std::uint64_t VirtualBus::bits_carried() const {
  std::lock_guard lock(mutex_);
  return bits_carried_;
}

void VirtualBus::deliver(const Endpoint* from, const Frame& frame) {
  std::lock_guard lock(mutex_);
  ++frames_carried_;
  bits_carried_ += frame_bits(frame);
  // Index loop: a sink may send (recursively) but never add or remove endpoints.
  for (std::size_t i = 0; i < endpoints_.size(); ++i) {
    Endpoint* ep = endpoints_[i];
    if (ep != from) ep->enqueue(frame);
  }
}

void VirtualBus::detach(const Endpoint* ep) {
  std::lock_guard lock(mutex_);
  endpoints_.erase(std::remove(endpoints_.begin(), endpoints_.end(), ep), endpoints_.end());
}

VirtualBus::Endpoint::Endpoint(VirtualBus& bus, std::size_t capacity, FrameSink* sink)
    : bus_(bus), sink_(sink), ring_(capacity) {
  filters_.reserve(16);
}

VirtualBus::Endpoint::~Endpoint() { bus_.detach(this); }

std::string_view VirtualBus::Endpoint::name() const { return bus_.name(); }

SendStatus VirtualBus::Endpoint::send(const Frame& frame) {
  if (!frame.valid())
    throw std::invalid_argument("VirtualBus: invalid frame (dlc > 8 or id out of range)");
  {
    std::lock_guard lock(mutex_);
    if (state_ == BusState::BusOff) {
      ++counters_.send_failures;
      return SendStatus::BusOff;
    }
    ++counters_.frames_sent;
    counters_.bits_sent += frame_bits(frame);
  }
  bus_.deliver(this, frame);
  return SendStatus::Ok;
}

bool VirtualBus::Endpoint::accepts(const Frame& f) const {
  if (state_ == BusState::BusOff) return false;
  if (filters_.empty()) return true;
  for (const Filter& flt : filters_)
    if (flt.extended == f.extended && (f.id & flt.mask) == (flt.id & flt.mask)) return true;
  return false;
}

void VirtualBus::Endpoint::enqueue(const Frame& f) {
  {
    std::lock_guard lock(mutex_);
    if (!accepts(f)) return;
    ++counters_.frames_received;
    counters_.bits_received += frame_bits(f);
    if (!sink_) {
      if (size_ == ring_.size()) {
        ++counters_.rx_overruns;
        return;
      }
      ring_[(head_ + size_) % ring_.size()] = f;
      ++size_;
    }
  }
  if (sink_) {
    sink_->on_frame(f);  // outside our own lock: the sink may send through us
  } else {
    ready_.notify_one();
  }
}

ReceiveStatus VirtualBus::Endpoint::receive(Frame& out, Clock::time_point deadline) {
  if (sink_) throw std::logic_error("VirtualBus: receive() on a sink endpoint");
  std::unique_lock lock(mutex_);
  if (size_ == 0) {
    if (deadline <= Clock::now()) return ReceiveStatus::Timeout;
    if (!ready_.wait_until(lock, deadline, [&] { return size_ > 0; }))
      return ReceiveStatus::Timeout;
  }
  out = ring_[head_];
  head_ = (head_ + 1) % ring_.size();
  --size_;
  return ReceiveStatus::Frame;
}

void VirtualBus::Endpoint::set_filters(std::span<const Filter> filters) {
  std::lock_guard lock(mutex_);
  filters_.assign(filters.begin(), filters.end());
}

BusState VirtualBus::Endpoint::state() const {
  std::lock_guard lock(mutex_);
  return state_;
}

BusCounters VirtualBus::Endpoint::counters() const {
  std::lock_guard lock(mutex_);
  return counters_;
}

void VirtualBus::Endpoint::inject_state(BusState state) {
  std::lock_guard lock(mutex_);
  state_ = state;
}

}  // namespace exodyad::can
