// One tick's PDO set of the dyad, encoded and decoded, ns per frame; and a
// whole lockstep tick through the CANopen stack over the VirtualBus.
//
// Per exo (the X2's node ids, compact drive layout of drive_setup.hpp):
// 4 drives x (TPDO1 statusword + torque, TPDO2 position + velocity, RPDO1
// controlword + target torque), 4 strain-gauge TPDOs (2 x int32), 2 foot
// sensor TPDOs (2 x int32), the handle (4 x u8), SYNC: 20 frames, 40 for two
// exos (the brief's "about 46" assumed a separate controlword RPDO).
#include <benchmark/benchmark.h>

#include <memory>
#include <vector>

#include "can/virtual_bus.hpp"
#include "canopen/cia402_drive.hpp"
#include "canopen/drive_setup.hpp"
#include "canopen/master.hpp"
#include "canopen/slave_node.hpp"
#include "canopen/sync.hpp"

namespace {

using namespace exodyad::canopen;
using exodyad::can::Frame;

struct Pdo {
  std::uint32_t cob;
  PdoMapping mapping;
  bool from_master;  // RPDO of a node
};

std::vector<Pdo> exo_pdos() {
  std::vector<Pdo> pdos;
  for (NodeId n = 1; n <= 4; ++n) {
    const DrivePdoLayout l = compact_drive_layout(n);
    pdos.push_back({l.status_torque.cob_id, l.status_torque.mapping, false});
    pdos.push_back({l.position_velocity.cob_id, l.position_velocity.mapping, false});
    pdos.push_back({l.command.cob_id, l.command.mapping, true});
  }
  const PdoMapping two_int32{{0x6401, 1, 32}, {0x6401, 2, 32}};
  for (NodeId n : {17, 18, 19, 20, 33, 34}) pdos.push_back({cob::tpdo(1, n), two_int32, false});
  pdos.push_back(
      {0x189, PdoMapping{{0x6000, 1, 8}, {0x6000, 2, 8}, {0x6000, 3, 8}, {0x6000, 4, 8}}, false});
  return pdos;
}

constexpr int kExos = 2;

void BM_EncodeTick(benchmark::State& state) {
  const std::vector<Pdo> pdos = exo_pdos();
  std::vector<PdoValues> values(pdos.size());
  for (std::size_t i = 0; i < values.size(); ++i)
    for (std::size_t k = 0; k < 8; ++k)
      values[i][k] = static_cast<std::uint32_t>(0x1234567 * (i + k));
  SyncProducer sync;
  Frame f;
  for (auto _ : state) {
    for (int exo = 0; exo < kExos; ++exo) {
      f = sync.next();
      benchmark::DoNotOptimize(f);
      for (std::size_t i = 0; i < pdos.size(); ++i) {
        encode_pdo(pdos[i].cob, pdos[i].mapping, values[i], f);
        benchmark::DoNotOptimize(f);
      }
    }
  }
  const double frames = kExos * (pdos.size() + 1);
  state.counters["frames_per_tick"] = frames;
  state.counters["time_per_frame"] = benchmark::Counter(
      frames, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_EncodeTick);

// Decoding as the receivers do it: the master dispatches every node TPDO
// (COB lookup, decode, bookkeeping), the drive decodes its RPDO, every node
// decodes the SYNC.
void BM_DecodeTick(benchmark::State& state) {
  const std::vector<Pdo> pdos = exo_pdos();
  exodyad::can::VirtualBus bus("bench");
  auto ep = bus.open();
  Master master(*ep);
  std::vector<Frame> wire;
  for (const Pdo& p : pdos) {
    if (!p.from_master) master.add_receive_pdo(p.cob, p.mapping);
    PdoValues v{};
    v.fill(0xA5A5A5A5);
    Frame f;
    encode_pdo(p.cob, p.mapping, v, f);
    wire.push_back(f);
  }
  const Frame sync = SyncProducer().next();
  Time now{};
  PdoValues rx{};
  for (auto _ : state) {
    for (int exo = 0; exo < kExos; ++exo) {
      std::uint8_t counter = 0;
      benchmark::DoNotOptimize(decode_sync(sync, cob::kSync, counter));
      for (std::size_t i = 0; i < pdos.size(); ++i) {
        if (pdos[i].from_master) {
          benchmark::DoNotOptimize(decode_pdo(pdos[i].mapping, wire[i], rx));
        } else {
          master.dispatch(wire[i], now);
        }
      }
    }
    benchmark::ClobberMemory();
  }
  const double frames = kExos * (pdos.size() + 1);
  state.counters["frames_per_tick"] = frames;
  state.counters["time_per_frame"] = benchmark::Counter(
      frames, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_DecodeTick);

// One simulated exo bus: 11 CANopen slaves as lockstep sinks.
struct ExoBus {
  class Clock : public TimeSource {
   public:
    Time now() const override { return t; }
    Time t{};
  };
  explicit ExoBus(const char* name) : bus(name), master_ep(bus.open()) {
    master = std::make_unique<Master>(*master_ep);
    const auto add = [&](const SlaveConfig& c) {
      auto od = std::make_unique<ObjectDictionary>();
      if (!c.cia402) {
        od->add<std::int32_t>(0x6401, 1, Access::RO, 1500, "raw", true);
        od->add<std::int32_t>(0x6401, 2, Access::RO, 0, "aux", true);
        for (std::uint8_t s = 1; s <= 4; ++s)
          od->add<std::uint8_t>(0x6000, s, Access::RO, 0, "button", true);
      }
      nodes.push_back(std::make_unique<SlaveNode>(c, std::move(od)));
      SlaveNode& node = *nodes.back();
      endpoints.push_back(bus.attach(node));
      node.connect(*endpoints.back());
      node.set_time_source(&clock);
      return &node;
    };
    for (NodeId n = 1; n <= 4; ++n) {
      SlaveConfig c;
      c.node_id = n;
      c.cia402 = true;
      SlaveNode* node = add(c);
      const DrivePdoLayout l = compact_drive_layout(n);
      node->pdos().set_default(SlavePdos::Direction::Transmit, 1, l.status_torque);
      node->pdos().set_default(SlavePdos::Direction::Transmit, 2, l.position_velocity);
      node->pdos().set_default(SlavePdos::Direction::Receive, 1, l.command);
      status.push_back(&master->add_receive_pdo(l.status_torque.cob_id, l.status_torque.mapping));
      master->add_receive_pdo(l.position_velocity.cob_id, l.position_velocity.mapping);
      command.push_back(&master->add_transmit_pdo(l.command.cob_id, l.command.mapping));
      drives.push_back(std::make_unique<Cia402Drive>(n, master->events()));
    }
    for (NodeId n : {17, 18, 19, 20, 33, 34, 9}) {
      SlaveConfig c;
      c.node_id = n;
      SlaveNode* node = add(c);
      PdoConfig p;
      p.cob_id = cob::tpdo(1, n);
      p.mapping = n == 9
                      ? PdoMapping{{0x6000, 1, 8}, {0x6000, 2, 8}, {0x6000, 3, 8}, {0x6000, 4, 8}}
                      : PdoMapping{{0x6401, 1, 32}, {0x6401, 2, 32}};
      node->pdos().set_default(SlavePdos::Direction::Transmit, 1, p);
      master->add_receive_pdo(p.cob_id, p.mapping);
    }
    for (auto& n : nodes) n->boot(clock.t);
    master->nmt().start(0);
    master->process(clock.t);
    master->events().clear();
  }
  void tick() {
    clock.t += std::chrono::microseconds(3003);
    master->send_sync(clock.t);
    master->process(clock.t);
    for (std::size_t i = 0; i < drives.size(); ++i) {
      drives[i]->on_statusword(status[i]->get<std::uint16_t>(0), clock.t);
      command[i]->set<std::uint16_t>(0, drives[i]->controlword(clock.t));
      command[i]->set<std::int16_t>(1, 100);
      master->send(*command[i]);
    }
    master->poll(clock.t);
    master->events().clear();
  }
  Clock clock;
  exodyad::can::VirtualBus bus;
  std::unique_ptr<exodyad::can::VirtualBus::Endpoint> master_ep;
  std::unique_ptr<Master> master;
  std::vector<std::unique_ptr<SlaveNode>> nodes;
  std::vector<std::unique_ptr<exodyad::can::VirtualBus::Endpoint>> endpoints;
  std::vector<ReceivePdo*> status;
  std::vector<TransmitPdo*> command;
  std::vector<std::unique_ptr<Cia402Drive>> drives;
};

void BM_LockstepTickTwoExos(benchmark::State& state) {
  ExoBus a("exo-a"), b("exo-b");
  const std::uint64_t before = a.bus.frames_carried() + b.bus.frames_carried();
  for (auto _ : state) {
    a.tick();
    b.tick();
  }
  const double frames =
      static_cast<double>(a.bus.frames_carried() + b.bus.frames_carried() - before);
  state.counters["frames_per_tick"] =
      benchmark::Counter(frames, benchmark::Counter::kAvgIterations);
  state.counters["time_per_frame"] =
      benchmark::Counter(frames, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_LockstepTickTwoExos);

}  // namespace
