#pragma once
// Bits on the wire and bus load. The CAN bus, not the CPU, limits how many
// exoskeletons fit on a channel at 333 Hz, so the engine computes the load of
// its PDO layout at start-up and refuses one above a ceiling.
#include <cstdint>
#include <span>

#include "can/frame.hpp"

namespace exodyad::can {

// Bits a frame occupies on the wire including the 3-bit interframe space,
// with worst-case bit stuffing (one stuff bit per 4 bits after the first of
// the stuffed region, SOF through CRC; ISO 11898-1). Standard data frame with
// n bytes: 47 + 8n + floor((34 + 8n - 1) / 4), i.e. 55 bits empty and 135
// bits with 8 bytes. Extended: 67 + 8n + floor((54 + 8n - 1) / 4). A remote
// frame carries no data bytes whatever its DLC.
std::uint32_t frame_bits(const Frame& frame);
std::uint32_t frame_bits(std::uint8_t data_bytes, bool extended = false, bool rtr = false);

// One frame sent periodically, `per_cycle` times per cycle.
struct PeriodicFrame {
  std::uint8_t data_bytes = 8;
  bool extended = false;
  std::uint32_t per_cycle = 1;
};

// Percentage of the bitrate a set of frames repeated at `rate_hz` occupies.
double load_percent(std::span<const PeriodicFrame> frames, double rate_hz, std::uint32_t bitrate);

}  // namespace exodyad::can
