// The pcap capture writer: the file header and records as the pcap format and
// LINKTYPE_CAN_SOCKETCAN define them, byte for byte (tcpdump.org), so that any reader of the
// format takes the file; what a real reader makes of it is tests/devices/test_tshark_interop.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include "can/pcap_writer.hpp"

namespace exodyad::can {
namespace {

using ::testing::ElementsAre;
using ::testing::ElementsAreArray;
using ::testing::HasSubstr;

std::vector<std::uint8_t> file_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

std::filesystem::path temp_file(const char* name) {
  return std::filesystem::path(::testing::TempDir()) / name;
}

TEST(SocketcanRecord, StandardFrameIdBigEndianThenLengthThenData) {
  EXPECT_THAT(socketcan_record(Frame::make(0x601, {0x2F, 0x60, 0x60, 0x00, 0x04})),
              ElementsAre(0x00, 0x00, 0x06, 0x01, 5, 0, 0, 0,  //
                          0x2F, 0x60, 0x60, 0x00, 0x04, 0, 0, 0));
}

TEST(SocketcanRecord, ExtendedAndRemoteFramesCarryTheirFlags) {
  Frame ext = Frame::make(0x1ABCDEF, {0x11});
  ext.extended = true;
  EXPECT_THAT(socketcan_record(ext),
              ElementsAre(0x81, 0xAB, 0xCD, 0xEF, 1, 0, 0, 0, 0x11, 0, 0, 0, 0, 0, 0, 0));
  Frame rtr;
  rtr.id = 0x705;
  rtr.rtr = true;
  rtr.dlc = 1;
  rtr.data[0] = 0xAA;  // a remote frame carries no data
  EXPECT_THAT(socketcan_record(rtr),
              ElementsAre(0x40, 0x00, 0x07, 0x05, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0));
}

TEST(SocketcanRecord, AnInvalidFrameIsRefused) {
  Frame f;
  f.id = 0x800;  // beyond 11 bits
  EXPECT_THROW(socketcan_record(f), std::invalid_argument);
}

TEST(PcapWriter, HeaderThenOneRecordPerFrame) {
  const auto path = temp_file("exodyad-pcap-writer.pcap");
  {
    PcapWriter w(path);
    w.write(Frame::make(0x080, {}), std::chrono::seconds(3) + std::chrono::microseconds(250));
    w.write(Frame::make(0x181, {0x37, 0x02}), std::chrono::nanoseconds(4'000'001'999));
    EXPECT_EQ(w.frames_written(), 2u);
  }
  const std::vector<std::uint8_t> b = file_bytes(path);
  ASSERT_EQ(b.size(), 24u + 2 * 32u);
  EXPECT_THAT(std::vector<std::uint8_t>(b.begin(), b.begin() + 24),
              ElementsAreArray({0xD4, 0xC3, 0xB2, 0xA1, 2,   0, 4, 0,     // magic (us), version 2.4
                                0,    0,    0,    0,    0,   0, 0, 0,     // zone, accuracy
                                16,   0,    0,    0,    227, 0, 0, 0}));  // snaplen, linktype
  EXPECT_THAT(std::vector<std::uint8_t>(b.begin() + 24, b.begin() + 40),
              ElementsAreArray({3, 0, 0, 0, 0xFA, 0, 0, 0, 16, 0, 0, 0, 16, 0, 0, 0}));
  EXPECT_THAT(std::vector<std::uint8_t>(b.begin() + 56, b.begin() + 72),
              ElementsAreArray({4, 0, 0, 0, 1, 0, 0, 0, 16, 0, 0, 0, 16, 0, 0, 0}));  // 1 us
  EXPECT_THAT(std::vector<std::uint8_t>(b.begin() + 72, b.end()),
              ElementsAreArray({0, 0, 0x01, 0x81, 2, 0, 0, 0, 0x37, 0x02, 0, 0, 0, 0, 0, 0}));
  std::filesystem::remove(path);
}

TEST(PcapWriter, AFileThatCannotBeCreatedIsNamed) {
  try {
    PcapWriter w("/nonexistent-dir/x.pcap");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent-dir/x.pcap: cannot create the capture file: "
                                    "No such file or directory"));
  }
}

TEST(PcapWriter, ANegativeTimestampIsRefused) {
  const auto path = temp_file("exodyad-pcap-negative.pcap");
  PcapWriter w(path);
  EXPECT_THROW(w.write(Frame::make(0x080, {}), std::chrono::nanoseconds(-1)),
               std::invalid_argument);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace exodyad::can
