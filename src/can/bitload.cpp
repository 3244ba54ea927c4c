#include "can/bitload.hpp"

namespace exodyad::can {

std::uint32_t frame_bits(std::uint8_t data_bytes, bool extended, bool rtr) {
  const std::uint32_t n = rtr ? 0u : (data_bytes > 8 ? 8u : data_bytes);
  // Stuffed region: SOF, arbitration, control, data and CRC sequence.
  const std::uint32_t stuffed = (extended ? 54u : 34u) + 8u * n;
  // Unstuffed: stuffed region + CRC delimiter, ACK slot and delimiter, 7 EOF, 3 IFS.
  const std::uint32_t fixed_tail = 1 + 2 + 7 + 3;
  return stuffed + fixed_tail + (stuffed - 1) / 4;
}

std::uint32_t frame_bits(const Frame& frame) {
  return frame_bits(frame.dlc, frame.extended, frame.rtr);
}

double load_percent(std::span<const PeriodicFrame> frames, double rate_hz, std::uint32_t bitrate) {
  double bits_per_cycle = 0.0;
  for (const PeriodicFrame& f : frames)
    bits_per_cycle += static_cast<double>(f.per_cycle) * frame_bits(f.data_bytes, f.extended);
  return 100.0 * bits_per_cycle * rate_hz / static_cast<double>(bitrate);
}

}  // namespace exodyad::can
