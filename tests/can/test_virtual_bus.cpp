#include <gtest/gtest.h>

#include <array>
#include <thread>
#include <vector>

#include "can/virtual_bus.hpp"

namespace exodyad::can {
namespace {

using namespace std::chrono_literals;

TEST(VirtualBus, DeliversToEveryOtherEndpointButNotTheSender) {
  VirtualBus bus("vbus");
  auto a = bus.open(), b = bus.open(), c = bus.open();
  const Frame f = Frame::make(0x181, {1, 2, 3});
  ASSERT_EQ(a->send(f), SendStatus::Ok);
  Frame got;
  ASSERT_EQ(b->try_receive(got), ReceiveStatus::Frame);
  EXPECT_EQ(got, f);
  ASSERT_EQ(c->try_receive(got), ReceiveStatus::Frame);
  EXPECT_EQ(got, f);
  EXPECT_EQ(a->try_receive(got), ReceiveStatus::Timeout);
  EXPECT_EQ(bus.frames_carried(), 1u);
  EXPECT_EQ(bus.bits_carried(), 85u);  // 3 data bytes: 47 + 24 + floor(57/4)
}

TEST(VirtualBus, FiltersSelectByMaskAndIdKind) {
  VirtualBus bus("vbus");
  auto tx = bus.open(), rx = bus.open();
  const std::array<Filter, 1> only_tpdo1{{{0x180, 0x780, false}}};
  rx->set_filters(only_tpdo1);
  tx->send(Frame::make(0x181, {1}));
  tx->send(Frame::make(0x281, {2}));
  Frame ext = Frame::make(0x181, {3});
  ext.extended = true;
  tx->send(ext);
  Frame got;
  ASSERT_EQ(rx->try_receive(got), ReceiveStatus::Frame);
  EXPECT_EQ(got.data[0], 1);
  EXPECT_EQ(rx->try_receive(got), ReceiveStatus::Timeout);
}

TEST(VirtualBus, FullQueueCountsOverrunsAndKeepsOldestFrames) {
  VirtualBus bus("vbus");
  auto tx = bus.open(), rx = bus.open(2);
  for (std::uint8_t i = 0; i < 5; ++i) tx->send(Frame::make(0x100, {i}));
  EXPECT_EQ(rx->counters().rx_overruns, 3u);
  Frame got;
  rx->try_receive(got);
  EXPECT_EQ(got.data[0], 0);
  rx->try_receive(got);
  EXPECT_EQ(got.data[0], 1);
}

TEST(VirtualBus, ReceiveTimesOutAtTheDeadline) {
  VirtualBus bus("vbus");
  auto rx = bus.open();
  Frame got;
  EXPECT_EQ(rx->receive(got, Clock::now() + 5ms), ReceiveStatus::Timeout);
}

TEST(VirtualBus, ReceiveWakesWhenAnotherThreadSends) {
  VirtualBus bus("vbus");
  auto tx = bus.open(), rx = bus.open();
  std::thread sender([&] { tx->send(Frame::make(0x80, {})); });
  Frame got;
  EXPECT_EQ(rx->receive(got, Clock::now() + 10s), ReceiveStatus::Frame);
  sender.join();
  EXPECT_EQ(got.id, 0x80u);
}

// A sink that answers every SYNC with one frame, from inside on_frame().
class Responder : public FrameSink {
 public:
  void on_frame(const Frame& f) override {
    if (f.id == 0x80) self->send(Frame::make(0x181, {count++}));
  }
  VirtualBus::Endpoint* self = nullptr;
  std::uint8_t count = 0;
};

TEST(VirtualBus, SinkAnswersBeforeSendReturns) {
  VirtualBus bus("vbus");
  auto master = bus.open();
  Responder r1, r2;
  auto n1 = bus.attach(r1), n2 = bus.attach(r2);
  r1.self = n1.get();
  r2.self = n2.get();
  master->send(Frame::make(0x80, {}));
  Frame got;
  int answers = 0;
  while (master->try_receive(got) == ReceiveStatus::Frame) ++answers;
  EXPECT_EQ(answers, 2);  // both nodes answered synchronously
  EXPECT_EQ(r1.count, 1);
}

TEST(VirtualBus, BusOffRefusesSendsAndReception) {
  VirtualBus bus("vbus");
  auto a = bus.open(), b = bus.open();
  b->inject_state(BusState::BusOff);
  EXPECT_EQ(b->send(Frame::make(0x1, {})), SendStatus::BusOff);
  a->send(Frame::make(0x2, {}));
  Frame got;
  EXPECT_EQ(b->try_receive(got), ReceiveStatus::Timeout);
  EXPECT_EQ(b->state(), BusState::BusOff);
  EXPECT_EQ(b->counters().send_failures, 1u);
  b->inject_state(BusState::ErrorActive);
  a->send(Frame::make(0x3, {}));
  EXPECT_EQ(b->try_receive(got), ReceiveStatus::Frame);
}

TEST(VirtualBus, InvalidFrameIsAProgrammingError) {
  VirtualBus bus("vbus");
  auto a = bus.open();
  Frame f = Frame::make(0x800, {});  // 12 bits in a standard id
  EXPECT_THROW(a->send(f), std::invalid_argument);
}

TEST(VirtualBus, ManyThreadsLoseNothingWithRoomInTheQueue) {
  VirtualBus bus("vbus");
  auto rx = bus.open(10000);
  std::vector<std::unique_ptr<VirtualBus::Endpoint>> txs;
  for (int i = 0; i < 4; ++i) txs.push_back(bus.open());
  std::vector<std::thread> threads;
  for (auto& tx : txs)
    threads.emplace_back([&tx] {
      for (int i = 0; i < 1000; ++i) tx->send(Frame::make(0x200, {}));
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(rx->counters().frames_received, 4000u);
  EXPECT_EQ(rx->counters().rx_overruns, 0u);
}

}  // namespace
}  // namespace exodyad::can
