#pragma once
// SYNC (CiA 301 7.2.5): an empty frame on COB 0x080, or one byte carrying a
// counter 1..overflow when the synchronous counter overflow value (0x1019) is
// 2..240.
#include <cstdint>

#include "can/frame.hpp"

namespace exodyad::canopen {

class SyncProducer {
 public:
  // counter_overflow 0: no counter; 2..240: counter; 1 and >240 are reserved
  // (std::invalid_argument).
  explicit SyncProducer(std::uint32_t cob_id = 0x080, std::uint8_t counter_overflow = 0);
  // The next SYNC frame (advances the counter).
  can::Frame next();
  std::uint8_t counter_overflow() const { return overflow_; }

 private:
  std::uint32_t cob_id_;
  std::uint8_t overflow_;
  std::uint8_t counter_ = 1;
};

// A SYNC on `cob_id`: counter is 0 when absent. False for any other frame or
// a SYNC longer than 1 byte (CiA 301: EMCY 0x8240 "unexpected SYNC data length").
enum class SyncDecode : std::uint8_t { NotSync, Sync, BadLength };
SyncDecode decode_sync(const can::Frame& f, std::uint32_t cob_id, std::uint8_t& counter);

}  // namespace exodyad::canopen
