// exodyad probe: the read-only commissioning scan of the description's exos (devices::probe_x2):
// one table per exo (object, value read, what the description expects or run would write,
// verdict), a summary, and an exit status that says whether everything matches.
#include <getopt.h>

#include <cstdio>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "backends/simulator_settings.hpp"
#include "can/socketcan_bus.hpp"
#include "can/virtual_bus.hpp"
#include "cli/command.hpp"
#include "cli/run_support.hpp"
#include "devices/x2_probe.hpp"
#include "hardware/hardware.hpp"
#include "script/text.hpp"
#include "sim/sim_dyad.hpp"

namespace exodyad::cli {
namespace {

constexpr const char* kProbeUsage =
    "usage: exodyad probe [--hw FILE] [--exo A|B] [--listen S] [--json]\n"
    "\n"
    "Read, through SDO only, what every node of the description's exos holds, and set it\n"
    "against what the description expects or what 'exodyad run' would write at start-up.\n"
    "Never writes an object, never sends an NMT command, a heartbeat or a PDO, never enables\n"
    "a drive: the nodes are left as they are. For each exo: the interface (state, bit rate,\n"
    "error counters), the frames seen unprompted, per node NMT state and heartbeat, identity,\n"
    "device type, error register and history; for the drives their modes, rated and maximum\n"
    "torque, position, 0x6007, 0x605A, heartbeats and PDOs; for the sensor nodes and the handle\n"
    "their TPDO; the IMU's reply to one poll. Without --hw: the built-in simulated dyad, its\n"
    "nodes in their factory state on in-process buses.\n"
    "\n"
    "options:\n"
    "  -w, --hw FILE     hardware description (default: hw/sim-dyad.lua)\n"
    "  -e, --exo A|B     only this exo (default: both)\n"
    "  -l, --listen S    how long to count unprompted frames, 0.1..60 s (default 2)\n"
    "  -j, --json        one JSON object on stdout instead of the tables\n"
    "  -h, --help        show this help and exit\n"
    "\n"
    "exit status: 0 every value matches, 5 differences (a verdict 'differs', or 'not\n"
    "readable' where something is expected), 1 an exo could not be reached (an interface\n"
    "that cannot be opened, no node answering), 2 usage error, 3 invalid description.\n";

int usage_error(const std::string& message) {
  std::fprintf(stderr, "exodyad probe: %s\n", message.c_str());
  std::fputs(kProbeUsage, stderr);
  return kExitUsage;
}

std::string json_string(const std::string& s) {
  std::string o = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      o += '\\';
      o += static_cast<char>(c);
    } else if (c < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      o += b;
    } else {
      o += static_cast<char>(c);
    }
  }
  return o + "\"";
}

void print_table(const devices::ProbeReport& r) {
  std::printf("exo %s on %s: %s, %.1f s\n", r.exo.c_str(), r.interface.c_str(),
              r.reached ? "reached" : "NOT REACHED", r.seconds);
  std::printf("  %-30s %-44s %-40s %-34s %s\n", "where", "object", "read", "expected", "verdict");
  for (const devices::ProbeLine& l : r.lines) {
    std::string verdict = devices::to_string(l.verdict);
    if (l.verdict == devices::ProbeVerdict::Differs)
      verdict += l.run_writes ? ", run writes it" : ", run refuses";
    std::printf("  %-30s %-44s %-40s %-34s %s\n", l.where.c_str(), l.object.c_str(),
                script::printable(l.read).c_str(), l.expected.c_str(), verdict.c_str());
  }
  int written = 0;
  for (const devices::ProbeLine& l : r.lines)
    written += l.verdict == devices::ProbeVerdict::Differs && l.run_writes;
  std::printf(
      "summary exo %s: %d match, %d differ (%d of them written by run, %d that run "
      "refuses or faults on), %d not readable, %d for information",
      r.exo.c_str(), r.count(devices::ProbeVerdict::Matches),
      r.count(devices::ProbeVerdict::Differs), written,
      r.count(devices::ProbeVerdict::Differs) - written,
      r.count(devices::ProbeVerdict::NotReadable), r.count(devices::ProbeVerdict::Info));
  if (!r.silent_nodes.empty()) {
    std::printf("; no SDO answer from node");
    for (canopen::NodeId n : r.silent_nodes) std::printf(" %u", unsigned{n});
  }
  std::printf("\n\n");
}

void print_json(const std::vector<devices::ProbeReport>& reports) {
  std::printf("{\"exos\": [");
  for (std::size_t i = 0; i < reports.size(); ++i) {
    const devices::ProbeReport& r = reports[i];
    std::printf(
        "%s{\"exo\": %s, \"interface\": %s, \"reached\": %s, \"seconds\": %.3f, \"lines\": [",
        i ? ", " : "", json_string(r.exo).c_str(), json_string(r.interface).c_str(),
        r.reached ? "true" : "false", r.seconds);
    for (std::size_t k = 0; k < r.lines.size(); ++k) {
      const devices::ProbeLine& l = r.lines[k];
      std::printf(
          "%s{\"where\": %s, \"object\": %s, \"read\": %s, \"expected\": %s, "
          "\"verdict\": %s, \"run_writes\": %s}",
          k ? ", " : "", json_string(l.where).c_str(), json_string(l.object).c_str(),
          json_string(l.read).c_str(), json_string(l.expected).c_str(),
          json_string(devices::to_string(l.verdict)).c_str(), l.run_writes ? "true" : "false");
    }
    std::printf("], \"differences\": %d}", r.differences());
  }
  std::printf("]}\n");
}

// The built-in simulated dyad in real time on in-process buses, and the probe's own endpoints.
struct SimulatedBench {
  std::array<std::unique_ptr<can::VirtualBus>, 2> main, imu;
  std::array<std::unique_ptr<can::VirtualBus::Endpoint>, 2> node_main, node_imu, probe_main,
      probe_imu;
  std::unique_ptr<sim::SimDyad> dyad;

  SimulatedBench(const engine::DyadConfig& d, const backends::SimulatorSettings& s) {
    sim::SimDyadConfig c;
    std::array<sim::RealTimeChannels, 2> ch{};
    for (int i = 0; i < 2; ++i) {
      c.hw[i] = d.exo[i].hw;
      c.users[i] = s.users[i];
      c.plant[i] = s.plant[i];
      if (c.plant[i].urdf.empty()) c.plant[i].urdf = d.urdf;
      c.plant[i].walking = false;
      main[i] = std::make_unique<can::VirtualBus>("sim-" + c.hw[i].name, d.exo[i].bitrate);
      node_main[i] = main[i]->open();
      probe_main[i] = main[i]->open();
      ch[i].main = node_main[i].get();
      if (c.hw[i].imu.present && c.hw[i].imu.separate_channel) {
        imu[i] =
            std::make_unique<can::VirtualBus>("sim-" + c.hw[i].name + "-imu", d.exo[i].bitrate);
        node_imu[i] = imu[i]->open();
        probe_imu[i] = imu[i]->open();
        ch[i].imu = node_imu[i].get();
      }
    }
    c.seed = s.seed;
    c.control_period = d.period();
    dyad = sim::SimDyad::real_time(c, ch);
    dyad->start();
  }
  ~SimulatedBench() {
    if (dyad) dyad->stop();
    for (auto& e : probe_main) e.reset();
    for (auto& e : probe_imu) e.reset();
    dyad.reset();
  }
};

}  // namespace

int run_probe(int argc, char** argv) {
  static const option kLong[] = {
      {"hw", required_argument, nullptr, 'w'},     {"exo", required_argument, nullptr, 'e'},
      {"listen", required_argument, nullptr, 'l'}, {"json", no_argument, nullptr, 'j'},
      {"help", no_argument, nullptr, 'h'},         {nullptr, 0, nullptr, 0},
  };
  std::string hw_file, only;
  bool json = false;
  double listen = 2.0;
  int c;
  opterr = 0;
  while ((c = getopt_long(argc, argv, ":w:e:l:jh", kLong, nullptr)) != -1) {
    switch (c) {
      case 'w':
        hw_file = optarg;
        break;
      case 'e':
        only = optarg;
        if (only != "A" && only != "B")
          return usage_error(std::string("--exo: must be A or B, got '") + optarg + "'");
        break;
      case 'l': {
        char* end = nullptr;
        listen = std::strtod(optarg, &end);
        if (end == optarg || *end != '\0' || !(listen >= 0.1 && listen <= 60))
          return usage_error(std::string("--listen: must be 0.1..60 s, got '") + optarg + "'");
        break;
      }
      case 'j':
        json = true;
        break;
      case 'h':
        std::fputs(kProbeUsage, stdout);
        return kExitOk;
      case ':':
        return usage_error(std::string("option ") + argv[optind - 1] + " needs an argument");
      default:
        return usage_error(std::string("unknown option '") + argv[optind - 1] + "'");
    }
  }
  if (optind < argc) return usage_error(std::string("unexpected argument '") + argv[optind] + "'");

  std::optional<script::HardwareDescription> hw;
  try {
    hw =
        script::load_hardware(hw_file.empty() ? default_hw_file() : std::filesystem::path(hw_file));
  } catch (const std::exception& e) {
    report(e.what());
    return kExitInvalid;
  }
  const engine::DyadConfig& d = hw->dyad;

  std::unique_ptr<SimulatedBench> bench;
  std::map<std::string, std::unique_ptr<can::SocketCanBus>> buses;
  std::vector<devices::ProbeReport> reports;
  bool unreachable = false;
  try {
    if (hw->simulated)
      bench = std::make_unique<SimulatedBench>(script::described_dyad(*hw), hw->simulator);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "exodyad probe: simulated dyad: %s\n", e.what());
    return kExitFailure;
  }
  for (int i = 0; i < 2; ++i) {
    const devices::X2Config& x = d.exo[i].hw;
    if (!only.empty() && x.name != only && (i == 0 ? "A" : "B") != only) continue;
    devices::ProbeOptions o;
    o.listen = std::chrono::milliseconds(static_cast<long>(listen * 1000));
    o.sdo_timeout = std::chrono::milliseconds(x.startup.sdo_timeout_ms);
    o.bitrate = d.exo[i].bitrate;
    can::Bus* main = nullptr;
    can::Bus* imu = nullptr;
    const bool imu_channel = x.imu.present && x.imu.separate_channel;
    if (bench) {
      main = bench->probe_main[i].get();
      imu = imu_channel ? bench->probe_imu[i].get() : nullptr;
    } else {
      try {
        for (const std::string* name : {&x.can_interface, &x.imu_interface}) {
          if (name == &x.imu_interface && !imu_channel) continue;
          if (!buses.count(*name)) buses[*name] = can::SocketCanBus::open(*name);
        }
      } catch (const std::exception& e) {
        std::fprintf(stderr, "exodyad probe: exo %s: %s\n", x.name.c_str(), e.what());
        unreachable = true;
        continue;
      }
      can::SocketCanBus* m = buses[x.can_interface].get();
      main = m;
      o.main_controller = m->controller_info();
      if (imu_channel) {
        can::SocketCanBus* b = buses[x.imu_interface].get();
        imu = b;
        o.imu_controller = b->controller_info();
      }
    }
    reports.push_back(devices::probe_x2(x, *main, imu, o));
    unreachable = unreachable || !reports.back().reached;
  }
  bench.reset();
  if (json) {
    print_json(reports);
  } else {
    for (const devices::ProbeReport& r : reports) print_table(r);
  }
  int differences = 0;
  for (const devices::ProbeReport& r : reports) differences += r.differences();
  if (unreachable) return kExitFailure;
  return differences ? kExitDiffers : kExitOk;
}

}  // namespace exodyad::cli
