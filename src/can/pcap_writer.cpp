#include "can/pcap_writer.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace exodyad::can {

namespace {

constexpr std::uint32_t kEffFlag = 0x80000000u;
constexpr std::uint32_t kRtrFlag = 0x40000000u;
constexpr std::uint32_t kRecordBytes = 16;

// The header fields are in the writer's byte order (the magic number tells the reader which);
// little-endian is written explicitly so that the file is the same on every host.
void le32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void le16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}

}  // namespace

std::array<std::uint8_t, 16> socketcan_record(const Frame& frame) {
  if (!frame.valid())
    throw std::invalid_argument("pcap: invalid frame (dlc > 8 or id out of range)");
  const std::uint32_t word =
      frame.id | (frame.extended ? kEffFlag : 0u) | (frame.rtr ? kRtrFlag : 0u);
  std::array<std::uint8_t, 16> r{};
  for (int i = 0; i < 4; ++i) r[i] = static_cast<std::uint8_t>(word >> (24 - 8 * i));
  r[4] = frame.dlc;
  if (!frame.rtr)
    for (std::uint8_t i = 0; i < frame.dlc; ++i) r[8 + i] = frame.data[i];
  return r;
}

PcapWriter::PcapWriter(const std::filesystem::path& path) : path_(path.string()) {
  file_ = std::fopen(path_.c_str(), "wb");
  if (!file_) throw Error(path_ + ": cannot create the capture file: " + std::strerror(errno));
  std::uint8_t h[24];
  le32(h, 0xA1B2C3D4u);  // microsecond timestamps
  le16(h + 4, 2);        // version 2.4
  le16(h + 6, 4);
  le32(h + 8, 0);   // this zone (always 0)
  le32(h + 12, 0);  // accuracy of timestamps (always 0)
  le32(h + 16, kRecordBytes);
  le32(h + 20, kLinktypeCanSocketcan);
  put(h, sizeof h);
}

PcapWriter::~PcapWriter() {
  if (file_) std::fclose(file_);
}

void PcapWriter::write(const Frame& frame, std::chrono::nanoseconds timestamp) {
  if (timestamp.count() < 0) throw std::invalid_argument("pcap: negative timestamp");
  const std::array<std::uint8_t, 16> record = socketcan_record(frame);
  const auto us = std::chrono::duration_cast<std::chrono::microseconds>(timestamp).count();
  std::uint8_t h[16];
  le32(h, static_cast<std::uint32_t>(us / 1'000'000));
  le32(h + 4, static_cast<std::uint32_t>(us % 1'000'000));
  le32(h + 8, kRecordBytes);   // captured
  le32(h + 12, kRecordBytes);  // on the wire
  put(h, sizeof h);
  put(record.data(), record.size());
  ++frames_;
}

void PcapWriter::flush() {
  if (std::fflush(file_) != 0)
    throw Error(path_ + ": cannot write the capture file: " + std::strerror(errno));
}

void PcapWriter::put(const void* bytes, std::size_t size) {
  if (std::fwrite(bytes, 1, size, file_) != size)
    throw Error(path_ + ": cannot write the capture file: " + std::strerror(errno));
}

}  // namespace exodyad::can
