#pragma once
// The Bus interface: what a CANopen master, a simulated node or a bring-up
// tool needs from a CAN channel. Implementations: SocketCanBus (Linux
// SocketCAN, CAN_RAW) and VirtualBus endpoints (in-process, for tests and the
// simulator).
//
// Programming errors (an invalid Frame) throw std::invalid_argument; the
// environment (a full queue, bus-off, a closed interface) is reported through
// return values and state(), never by throwing in the hot path.
#include <chrono>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string_view>

#include "can/frame.hpp"

namespace exodyad::can {

using Clock = std::chrono::steady_clock;

// A channel that cannot be opened or configured (start-up only; the message
// names the interface and the reason, e.g. "can9: no such interface").
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Fault confinement state of the channel (ISO 11898-1).
enum class BusState : std::uint8_t { ErrorActive, ErrorWarning, ErrorPassive, BusOff };
const char* to_string(BusState s);

// Accept a frame when (frame.id & mask) == (id & mask) and the id kind
// (standard or extended) matches. An empty filter list accepts everything.
struct Filter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
  bool extended = false;
};

enum class SendStatus : std::uint8_t { Ok, QueueFull, BusOff, Down };
enum class ReceiveStatus : std::uint8_t { Frame, Timeout, Down };

struct BusCounters {
  std::uint64_t frames_sent = 0;
  std::uint64_t frames_received = 0;
  std::uint64_t bits_sent = 0;  // bits on the wire, worst-case stuffing (see bitload.hpp)
  std::uint64_t bits_received = 0;
  std::uint64_t send_failures = 0;  // any SendStatus other than Ok
  std::uint64_t rx_overruns = 0;    // frames dropped because the receive queue was full
  std::uint64_t error_frames = 0;   // error frames seen (SocketCAN) or injected (virtual)
};

class Bus {
 public:
  virtual ~Bus() = default;
  Bus() = default;
  Bus(const Bus&) = delete;
  Bus& operator=(const Bus&) = delete;

  virtual std::string_view name() const = 0;
  // Queue one frame for transmission without blocking.
  virtual SendStatus send(const Frame& frame) = 0;
  // Wait for one accepted frame until the deadline (steady clock).
  virtual ReceiveStatus receive(Frame& out, Clock::time_point deadline) = 0;
  // Non-blocking receive.
  ReceiveStatus try_receive(Frame& out) { return receive(out, Clock::time_point::min()); }
  // Replace the acceptance filters (empty: accept all).
  virtual void set_filters(std::span<const Filter> filters) = 0;
  virtual BusState state() const = 0;
  virtual BusCounters counters() const = 0;
};

}  // namespace exodyad::can
