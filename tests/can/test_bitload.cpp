#include <gtest/gtest.h>

#include <array>

#include "can/bitload.hpp"

namespace exodyad::can {
namespace {

// Frames whose worst-case length is known from ISO 11898-1 arithmetic:
// 44 + 8n fixed bits + 3 IFS, plus one stuff bit per 4 of the 34 + 8n stuffed.
TEST(FrameBits, StandardFramesOfKnownLength) {
  EXPECT_EQ(frame_bits(0), 55u);  // SYNC
  EXPECT_EQ(frame_bits(2), 75u);  // NMT command, target torque RPDO
  EXPECT_EQ(frame_bits(4), 95u);
  EXPECT_EQ(frame_bits(8), 135u);  // full PDO
}

TEST(FrameBits, ExtendedAndRemote) {
  EXPECT_EQ(frame_bits(8, true), 160u);
  EXPECT_EQ(frame_bits(0, true), 80u);
  Frame rtr = Frame::make(0x701, {});
  rtr.rtr = true;
  rtr.dlc = 8;  // a remote frame's DLC carries no data on the wire
  EXPECT_EQ(frame_bits(rtr), 55u);
}

TEST(LoadPercent, OneFullFrameAtOneKilohertz) {
  const std::array<PeriodicFrame, 1> f{{{8, false, 1}}};
  EXPECT_DOUBLE_EQ(load_percent(f, 1000.0, 1'000'000), 13.5);
}

TEST(LoadPercent, SumsFrameKindsAndCounts) {
  // SYNC + 4 x 8-byte + 4 x 2-byte at 333 Hz on 1 Mbit/s:
  // (55 + 540 + 300) bits * 333 / 1e6 = 29.8035 %.
  const std::array<PeriodicFrame, 3> f{{{0, false, 1}, {8, false, 4}, {2, false, 4}}};
  EXPECT_NEAR(load_percent(f, 333.0, 1'000'000), 29.8035, 1e-9);
}

}  // namespace
}  // namespace exodyad::can
