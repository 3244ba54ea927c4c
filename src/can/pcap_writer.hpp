#pragma once
// A capture file of CAN frames in the classic pcap format with link type LINKTYPE_CAN_SOCKETCAN
// (227): the file Wireshark, tshark and tcpdump read, so that an exchange recorded here can be
// decoded by a CANopen dissector that is not this project's. Each record is Linux's struct
// can_frame (16 bytes), its identifier word in network byte order as the link type defines it
// (tcpdump.org, "LINKTYPE_CAN_SOCKETCAN"). Start-up and tests only: it does file I/O.
#include <array>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

#include "can/bus.hpp"

namespace exodyad::can {

inline constexpr std::uint32_t kLinktypeCanSocketcan = 227;

// The 16 bytes of one record: id | CAN_EFF_FLAG (0x80000000) | CAN_RTR_FLAG (0x40000000),
// big-endian; the data length; three bytes of padding and reserved fields; 8 data bytes (those
// beyond dlc zero).
std::array<std::uint8_t, 16> socketcan_record(const Frame& frame);

class PcapWriter {
 public:
  // Creates (or truncates) `path` and writes the file header (microsecond timestamps, snapshot
  // length 16). Throws can::Error "<path>: <reason>" when the file cannot be written.
  explicit PcapWriter(const std::filesystem::path& path);
  ~PcapWriter();
  PcapWriter(const PcapWriter&) = delete;
  PcapWriter& operator=(const PcapWriter&) = delete;

  // One frame at `timestamp` (since any origin; Wireshark shows it as time since the epoch).
  // Throws std::invalid_argument for an invalid frame or a negative timestamp, can::Error when
  // the write fails.
  void write(const Frame& frame, std::chrono::nanoseconds timestamp);
  // Flushes what was written to the file (can::Error on failure).
  void flush();
  std::uint64_t frames_written() const { return frames_; }

 private:
  void put(const void* bytes, std::size_t size);

  std::string path_;
  std::FILE* file_ = nullptr;
  std::uint64_t frames_ = 0;
};

}  // namespace exodyad::can
