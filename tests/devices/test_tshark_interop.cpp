// Interoperability evidence that does not come from this project's own stack: one simulated X2
// in its factory state is started up by the master (X2Device) and driven for three seconds of
// PDO traffic on the in-process bus, every frame of its drives-and-sensors channel is written to
// a pcap capture (LINKTYPE_CAN_SOCKETCAN), and Wireshark's CANopen dissector (tshark, "Decode As"
// can.subdissector = canopen) decodes it. What Wireshark reads must be what the description's
// drive set-up meant: every SDO download the start-up sent, its index, sub-index, size and value,
// in order per drive; the NMT commands; SYNC; every PDO on the COB-ID of the layout, the target
// torque commanded in it. Two set-ups: the lab's (profile torque, the drives' factory PDO
// mapping kept, hw/lab-dyad.lua) and the compact one in cyclic synchronous torque (PDOs
// remapped, 0x60C2 / 0x1006 written).
//
// Skipped only where tshark is not installed (scripts/setup installs it). The captures stay in
// the build tree (tests/devices/interop-*.pcap) for a look in Wireshark.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "can/pcap_writer.hpp"
#include "sim/x2_fixture.hpp"

namespace exodyad::sim::testing {
namespace {

namespace fs = std::filesystem;
using devices::DriveMode;
using devices::PdoLayout;

std::string find_tshark() {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "/usr/bin:/bin");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    const fs::path p = fs::path(dir.empty() ? "." : dir) / "tshark";
    if (::access(p.c_str(), X_OK) == 0) return p.string();
  }
  return {};
}

// Every frame the exo's main channel carries, in bus order (attached before the nodes, the
// recorder sees a request before the answer its delivery causes).
class Recorder final : public can::FrameSink {
 public:
  Recorder(const fs::path& path, const SteppedClock& clock) : pcap_(path), clock_(clock) {}
  void on_frame(const can::Frame& f) override { pcap_.write(f, clock_.now().time_since_epoch()); }
  can::PcapWriter& pcap() { return pcap_; }

 private:
  can::PcapWriter pcap_;
  const SteppedClock& clock_;
};

// One frame as tshark decoded it ("" where the dissector set no such field).
struct Decoded {
  std::map<std::string, std::string> f;
  const std::string& operator[](const std::string& k) const {
    static const std::string none;
    auto it = f.find(k);
    return it == f.end() ? none : it->second;
  }
  unsigned num(const std::string& k) const {
    return static_cast<unsigned>(std::stoul((*this)[k], nullptr, 0));
  }
  bool has(const std::string& k) const { return !(*this)[k].empty(); }
};

const std::vector<std::string> kFields = {"frame.number",
                                          "can.id",
                                          "canopen.function_code",
                                          "canopen.node_id",
                                          "canopen.nmt_ctrl.cd",
                                          "canopen.nmt_ctrl.node_id",
                                          "canopen.nmt_guard.state",
                                          "canopen.sdo.ccs",
                                          "canopen.sdo.scs",
                                          "canopen.sdo.e",
                                          "canopen.sdo.s",
                                          "canopen.sdo.n",
                                          "canopen.sdo.main_idx",
                                          "canopen.sdo.sub_idx",
                                          "canopen.sdo.data.bytes",
                                          "canopen.sdo.abort_code",
                                          "canopen.pdo.data.bytes",
                                          "_ws.malformed",
                                          "_ws.col.Info"};

// tshark -r FILE with CAN decoded as CANopen, one line per frame, the fields above.
std::vector<Decoded> decode(const std::string& tshark, const fs::path& pcap, std::string& error) {
  const fs::path out = fs::path(pcap).replace_extension(".tshark.txt");
  const fs::path err = fs::path(pcap).replace_extension(".tshark.err");
  std::string cmd = tshark + " -n -r '" + pcap.string() +
                    "' -d can.subdissector,canopen -T fields -E separator=/t -E occurrence=f";
  for (const std::string& k : kFields) cmd += " -e " + k;
  cmd += " > '" + out.string() + "' 2> '" + err.string() + "'";
  const int status = std::system(cmd.c_str());
  std::vector<Decoded> frames;
  if (status != 0) {
    std::ifstream e(err);
    error = cmd + "\nexit status " + std::to_string(status) + ":\n" +
            std::string(std::istreambuf_iterator<char>(e), {});
    return frames;
  }
  std::ifstream in(out);
  for (std::string line; std::getline(in, line);) {
    Decoded d;
    std::stringstream cols(line);
    std::string v;
    for (const std::string& k : kFields) {
      if (!std::getline(cols, v, '\t')) v.clear();
      d.f[k] = v;
    }
    frames.push_back(std::move(d));
  }
  return frames;
}

// Little-endian bytes as hex ("04000000"), the first `size` of them.
std::uint32_t le_value(const std::string& hex, int size) {
  std::uint32_t v = 0;
  for (int i = 0; i < size && 2 * i + 1 < static_cast<int>(hex.size()); ++i)
    v |= static_cast<std::uint32_t>(std::stoul(hex.substr(2 * i, 2), nullptr, 16)) << (8 * i);
  return v;
}

struct SdoWrite {
  std::uint16_t index;
  std::uint8_t sub;
  int size;  // bytes
  std::uint32_t value;
  bool operator==(const SdoWrite&) const = default;
};
std::ostream& operator<<(std::ostream& o, const SdoWrite& w) {
  char b[48];
  std::snprintf(b, sizeof b, "0x%04X:%02X = 0x%X (%d bytes)", w.index, w.sub, w.value, w.size);
  return o << b;
}

struct Case {
  const char* name;
  DriveMode mode;
  PdoLayout layout;
  int error_behaviour;
  int quick_stop_option;
};

// What the drive set-up of `s` means for drive `n`, written out by hand from CiA 301 / 402 (not
// from the code that encodes it): the objects and values, in the order start-up writes them.
std::vector<SdoWrite> planned_writes(const Case& s, unsigned n) {
  std::vector<SdoWrite> w;
  if (s.layout == PdoLayout::Compact) {
    // configure a PDO: invalidate its COB-ID, transmission type, mapping count 0, the entries,
    // the count, the valid COB-ID (CiA 301 7.5.2.35 ff.)
    const auto remap = [&](std::uint16_t comm, std::uint32_t cob, std::uint8_t type,
                           std::vector<std::uint32_t> entries) {
      const auto map = static_cast<std::uint16_t>(comm + 0x200);
      w.push_back({comm, 1, 4, 0x80000000u | cob});
      w.push_back({comm, 2, 1, type});
      w.push_back({map, 0, 1, 0});
      for (std::size_t i = 0; i < entries.size(); ++i)
        w.push_back({map, static_cast<std::uint8_t>(i + 1), 4, entries[i]});
      w.push_back({map, 0, 1, static_cast<std::uint32_t>(entries.size())});
      w.push_back({comm, 1, 4, cob});
    };
    remap(0x1800, 0x180 + n, 1, {0x60410010, 0x60770010});     // statusword, torque actual
    remap(0x1801, 0x280 + n, 1, {0x60640020, 0x606C0020});     // position, velocity actual
    w.push_back({0x1802, 1, 4, 0x80000380u + n});              // factory TPDO3 switched off
    remap(0x1400, 0x200 + n, 0xFF, {0x60400010, 0x60710010});  // controlword, target torque
    w.push_back({0x1403, 1, 4, 0x80000500u + n});              // factory RPDO4 switched off
  }
  w.push_back({0x1017, 0, 2, 50});                  // heartbeat every 50 ms
  w.push_back({0x1016, 1, 4, (80u << 16) | 150u});  // the master (80) within 150 ms
  w.push_back({0x6007, 0, 2, 1});                   // heartbeat lost: fault
  if (s.error_behaviour >= 0)
    w.push_back({0x1029, 1, 1, static_cast<std::uint32_t>(s.error_behaviour)});
  if (s.quick_stop_option >= 0)
    w.push_back({0x605A, 0, 2, static_cast<std::uint32_t>(s.quick_stop_option)});
  w.push_back({0x6072, 0, 2, 2559});  // 100 Nm / (0.319 Nm x 122.5 / 1000)
  if (s.mode == DriveMode::CyclicSyncTorque) {
    w.push_back({0x60C2, 2, 1, 0xFC});  // 10^-4 s
    w.push_back({0x60C2, 1, 1, 30});    // x 30: 3 ms
    w.push_back({0x1006, 0, 4, 3000});  // us
  }
  w.push_back({0x6060, 0, 1, s.mode == DriveMode::CyclicSyncTorque ? 10u : 4u});
  return w;
}

class TsharkInterop : public OneExo, public ::testing::WithParamInterface<Case> {
 protected:
  void SetUp() override {
    tshark = find_tshark();
    if (tshark.empty())
      GTEST_SKIP() << "tshark is not installed (Debian package tshark; scripts/setup installs "
                      "it): the capture cannot be decoded by Wireshark's CANopen dissector";
    const Case& s = GetParam();
    hw.drive_setup.drive_mode = s.mode;
    hw.drive_setup.pdo_layout = s.layout;
    hw.drive_setup.error_behaviour = s.error_behaviour;
    hw.quick_stop_option = s.quick_stop_option;
    // As hw/lab-dyad.lua: the sensor nodes and the handle keep their own TPDOs.
    hw.strain_pdo.configure = false;
    hw.foot_pdo.configure = false;
    hw.handle.configure = false;
  }

  // Start-up, enable, `ticks` cycles with a torque commanded, all recorded to `path`.
  void record(const fs::path& path, int cycles) {
    recorder = std::make_unique<Recorder>(path, clock);
    build({}, recorder.get());
    start_up();
    enable();
    dev->set_torque({10.0, 10.0, 0.0, 0.0});
    ticks(cycles);
    recorder->pcap().flush();
  }

  std::string tshark;
  // The recorder goes first: the fixture's endpoints outlive this class's members.
  ~TsharkInterop() override { first_main.reset(); }

  std::unique_ptr<Recorder> recorder;
};

TEST_P(TsharkInterop, WiresharkDecodesWhatTheDriveSetUpMeant) {
  const Case& s = GetParam();
  const fs::path pcap = fs::path(EXODYAD_BINARY_DIR) / "tests" / "devices" /
                        (std::string("interop-") + s.name + ".pcap");
  fs::create_directories(pcap.parent_path());
  constexpr int kCycles = 1000;  // 3 s at 333 Hz
  record(pcap, kCycles);
  std::string error;
  const std::vector<Decoded> frames = decode(tshark, pcap, error);
  ASSERT_TRUE(error.empty()) << error;
  ASSERT_EQ(frames.size(), recorder->pcap().frames_written()) << pcap;
  std::printf("[ measured ] %s: %zu frames recorded (%s), all decoded by tshark\n", s.name,
              frames.size(), pcap.c_str());

  const std::set<unsigned> drives(hw.drive_nodes.begin(), hw.drive_nodes.end());
  std::map<unsigned, std::vector<SdoWrite>> written;  // per drive, in order
  std::vector<std::pair<unsigned, unsigned>> nmt;     // command, node
  std::map<unsigned, int> pdo_frames;                 // COB-ID -> frames
  std::set<unsigned> booted;
  int syncs = 0;
  const Decoded* pending = nullptr;  // the last download request, until its response
  for (const Decoded& d : frames) {
    const std::string at = "frame " + d["frame.number"] + " (" + d["_ws.col.Info"] + ")";
    ASSERT_FALSE(d.has("_ws.malformed")) << at;
    ASSERT_TRUE(d.has("canopen.function_code")) << at << ": not decoded as CANopen";
    ASSERT_FALSE(d.has("canopen.sdo.abort_code")) << at;
    const unsigned id = d.num("can.id"), fc = d.num("canopen.function_code");
    const unsigned node = d.num("canopen.node_id");
    EXPECT_EQ(fc, id >> 7) << at;  // the dissector's own split of the COB-ID
    EXPECT_EQ(node, id & 0x7F) << at;
    if (fc == 0x0) {
      nmt.emplace_back(d.num("canopen.nmt_ctrl.cd"), d.num("canopen.nmt_ctrl.node_id"));
    } else if (fc == 0x1 && node == 0) {
      EXPECT_EQ(d["_ws.col.Info"], "SYNC") << at;
      ++syncs;
    } else if (fc >= 0x3 && fc <= 0xA) {
      // PDOn (tx) on 0x180 + 0x100 (n - 1), PDOn (rx) on 0x200 + 0x100 (n - 1)
      const unsigned n = (fc - 1) / 2;
      EXPECT_EQ(d["_ws.col.Info"], "PDO" + std::to_string(n) + (fc % 2 ? " (tx)" : " (rx)")) << at;
      ++pdo_frames[id];
    } else if (fc == 0xC && drives.count(node) && d.num("canopen.sdo.ccs") == 1) {
      ASSERT_EQ(pending, nullptr) << at << ": a second request before the response";
      ASSERT_EQ(d["canopen.sdo.e"], "1") << at << ": not expedited";
      ASSERT_EQ(d["canopen.sdo.s"], "1") << at << ": size not indicated";
      const int size = 4 - static_cast<int>(d.num("canopen.sdo.n"));
      written[node].push_back({static_cast<std::uint16_t>(d.num("canopen.sdo.main_idx")),
                               static_cast<std::uint8_t>(d.num("canopen.sdo.sub_idx")), size,
                               le_value(d["canopen.sdo.data.bytes"], size)});
      pending = &d;
    } else if (fc == 0xB && pending && d.num("canopen.sdo.scs") == 3) {
      EXPECT_EQ(node, pending->num("canopen.node_id")) << at;
      EXPECT_EQ(d["canopen.sdo.main_idx"], (*pending)["canopen.sdo.main_idx"]) << at;
      EXPECT_EQ(d["canopen.sdo.sub_idx"], (*pending)["canopen.sdo.sub_idx"]) << at;
      pending = nullptr;
    } else if (fc == 0xE && d["canopen.nmt_guard.state"] == "0x00") {
      booted.insert(node);
    }
  }

  // Every download, to every drive, is the plan's, in its order; and there was no other.
  ASSERT_EQ(written.size(), 4u);
  for (unsigned n : drives)
    EXPECT_THAT(written[n], ::testing::ElementsAreArray(planned_writes(s, n))) << "drive " << n;

  // NMT: reset communication of all nodes (0x82 to 0), then start (0x01) of each, once.
  std::vector<unsigned> all = {hw.drive_nodes.begin(), hw.drive_nodes.end()};
  all.insert(all.end(), hw.strain_nodes.begin(), hw.strain_nodes.end());
  all.insert(all.end(), hw.foot_nodes.begin(), hw.foot_nodes.end());
  all.push_back(hw.handle.node);
  ASSERT_FALSE(nmt.empty());
  EXPECT_EQ(nmt.front(), std::make_pair(0x82u, 0u));
  std::multiset<unsigned> started;
  for (std::size_t i = 1; i < nmt.size(); ++i) {
    EXPECT_EQ(nmt[i].first, 0x01u) << "NMT command " << i;
    started.insert(nmt[i].second);
  }
  EXPECT_EQ(started, std::multiset<unsigned>(all.begin(), all.end()));
  EXPECT_EQ(booted, std::set<unsigned>(all.begin(), all.end()));  // boot-ups after the reset

  // SYNC every cycle; the PDOs of the layout, on every SYNC, and no other PDO.
  EXPECT_GE(syncs, kCycles);
  std::map<unsigned, int> expected;
  for (unsigned n : drives) {
    const std::vector<unsigned> cobs =
        s.layout == PdoLayout::Factory
            ? std::vector<unsigned>{0x180 + n, 0x280 + n, 0x380 + n, 0x200 + n, 0x500 + n}
            : std::vector<unsigned>{0x180 + n, 0x280 + n, 0x200 + n};
    for (unsigned cob : cobs) expected[cob] = 0;
  }
  for (unsigned n : hw.strain_nodes) expected[0x180 + n] = 0;
  for (unsigned n : hw.foot_nodes) expected[0x180 + n] = 0;
  expected[0x180 + hw.handle.node] = 0;
  std::set<unsigned> seen, wanted;
  for (const auto& [cob, count] : pdo_frames) seen.insert(cob);
  for (const auto& [cob, count] : expected) wanted.insert(cob);
  EXPECT_EQ(seen, wanted);
  for (unsigned n : drives) {
    EXPECT_GE(pdo_frames[0x180 + n], kCycles) << n;
    EXPECT_GE(pdo_frames[0x280 + n], kCycles) << n;
  }

  // The target torque in the last RPDO to each drive: 10 Nm at the left hip (+1) and knee (-1)
  // = +-256 units of 0.0390775 Nm, 0 at the right joints. Factory: RPDO4 carries it alone;
  // compact: RPDO1 after the controlword.
  std::map<unsigned, std::string> last;
  for (const Decoded& d : frames) last[d.num("can.id")] = d["canopen.pdo.data.bytes"];
  const auto target = [&](unsigned n) {
    return s.layout == PdoLayout::Factory ? last[0x500 + n] : last[0x200 + n].substr(4);
  };
  EXPECT_EQ(target(1), "0001");
  EXPECT_EQ(target(2), "00ff");
  EXPECT_EQ(target(3), "0000");
  EXPECT_EQ(target(4), "0000");
}

INSTANTIATE_TEST_SUITE_P(
    SetUps, TsharkInterop,
    ::testing::Values(Case{"lab_profile_torque_factory", DriveMode::ProfileTorque,
                           PdoLayout::Factory, -1, -1},
                      Case{"cst_compact", DriveMode::CyclicSyncTorque, PdoLayout::Compact, 2, 2}),
    [](const ::testing::TestParamInfo<Case>& i) { return std::string(i.param.name); });

}  // namespace
}  // namespace exodyad::sim::testing
