#pragma once
// The backpack IMU's raw CAN exchange (Technaid, not CANopen), one poll and one reply per tick,
// shared by the master (X2Device) and the simulated responder (sim::X2Nodes).
//
// What is known (the public CORC driver's behaviour, used as facts; docs/hardware.md): commands go
// to the IMU's network id as one-byte frames (a mode letter, 's' stops the capture); the IMUs are
// polled with an EMPTY frame to the broadcast id 0x3F; each IMU replies on network id + 16 with
// its data as consecutive float32 values split over as many 8-byte frames as needed. In the
// quaternion + gyro mode ('K') that is 7 floats, 28 bytes, in 4 frames (8, 8, 8, 4 bytes):
//   quaternion x, y, z, w (unit), gyro x, y, z (rad/s).
// ASSUMPTIONS TO CHECK ON THE DEVICE: the floats are little-endian IEEE 754 (CORC reinterprets
// the bytes on a little-endian host), the gyro is in rad/s, the frames of one reply arrive in
// order, and an IMU answers the broadcast poll (poll_id) as well as its own id.
//
// Per tick the master sends the poll right after the SYNC; the reply counts for that cycle when
// all of its frames arrived. No allocation.
#include <array>
#include <cstdint>

#include "can/frame.hpp"
#include "devices/x2_config.hpp"

namespace exodyad::devices::technaid {

inline constexpr std::uint8_t kModeQuaternionGyro = 'K';
inline constexpr std::uint8_t kStopCapture = 's';
inline constexpr int kReplyFloats = 7;
inline constexpr int kReplyBytes = 4 * kReplyFloats;
inline constexpr int kReplyFrames = (kReplyBytes + 7) / 8;

struct ImuSample {
  std::array<float, 4> quaternion{0, 0, 0, 1};  // x, y, z, w (the device's order)
  std::array<float, 3> gyro{0, 0, 0};           // rad/s, IMU frame
};

constexpr std::uint32_t reply_id(const ImuConfig& c) { return c.network_id + 16u; }

can::Frame poll_frame(const ImuConfig& c);                           // empty frame on poll_id
can::Frame command_frame(const ImuConfig& c, std::uint8_t command);  // 1 byte on network_id
// The reply frames of one sample, in order.
void encode_reply(const ImuConfig& c, const ImuSample& sample,
                  std::array<can::Frame, kReplyFrames>& out);

// Master side: assembles one reply per cycle.
class ReplyAssembler {
 public:
  explicit ReplyAssembler(const ImuConfig& c) : reply_id_(reply_id(c)) {}
  void begin_cycle() {
    received_ = 0;
    bytes_ = 0;
  }
  // True if the frame belongs to the IMU (consumed), whether or not it completed the reply.
  bool on_frame(const can::Frame& f);
  bool complete() const { return bytes_ == kReplyBytes; }
  // The last complete sample (valid after the first complete reply).
  const ImuSample& sample() const { return sample_; }
  std::uint64_t replies() const { return replies_; }
  std::uint64_t malformed() const { return malformed_; }

 private:
  std::uint32_t reply_id_;
  std::array<std::uint8_t, kReplyBytes> buffer_{};
  int received_ = 0;  // frames this cycle
  int bytes_ = 0;
  ImuSample sample_;
  std::uint64_t replies_ = 0, malformed_ = 0;
};

}  // namespace exodyad::devices::technaid
