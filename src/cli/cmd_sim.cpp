// exodyad sim: the simulated dyad as its own process on named CAN buses, in real time, so that
// an engine in another process (or on another machine) can be tried against it.
//   exodyad sim --bus-a IF --bus-b IF [--imu-bus-a IF] [--imu-bus-b IF] [--seed N]
//               [--duration S] [--period MS] [--urdf FILE] [--supported-modes MASK]
//               [--abort-connection-option N] [--abort-connection-fixed]
// Prints one "ready" line on stdout once the nodes are on the bus and a line for every change
// of a drive's CiA 402 state (so that a test sees the drives fault by themselves when the engine
// dies), then runs until SIGINT or SIGTERM (or --duration) and exits 0. Lines on stdin press
// and release the handles' buttons ("press A red"): the operator of a button test.
#include <getopt.h>
#include <poll.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <system_error>
#include <thread>

#include "can/socketcan_bus.hpp"
#include "cli/command.hpp"
#include "hardware/hardware.hpp"
#include "model/model.hpp"
#include "sim/sim_dyad.hpp"

namespace exodyad::cli {
namespace {

constexpr const char* kSimUsage =
    "usage: exodyad sim --bus-a IF --bus-b IF [--imu-bus-a IF] [--imu-bus-b IF]\n"
    "                   [--seed N] [--duration S] [--period MS] [--urdf FILE]\n"
    "                   [--supported-modes MASK] [--abort-connection-option N]\n"
    "                   [--abort-connection-fixed]\n"
    "\n"
    "Run the simulated dyad (the paper's users A and B in two simulated X2s) as CANopen\n"
    "slaves on SocketCAN interfaces, in real time: 4 drives (nodes 1..4), 4 strain gauges\n"
    "(17..20), 2 foot sensors (33, 34) and the handle (9) per exo on its bus, and the\n"
    "backpack IMU (raw CAN, Technaid) on its IMU bus or, without one, on the exo's bus.\n"
    "The nodes power on in the X2's factory state (the drives' own PDO mapping, no\n"
    "heartbeat); the drive options below change what the drives are at power-on. Each\n"
    "user stands until his exo's four drives are in operation enabled, then walks. The\n"
    "plants advance with the wall clock whether or not SYNCs arrive: an engine that dies\n"
    "leaves drives that react by themselves, as their 0x6007 says, when their heartbeat\n"
    "consumer times out.\n"
    "\n"
    "Prints 'exodyad sim: ready ...' on stdout when the nodes have booted, then a line\n"
    "'exodyad sim: exo A: drive left hip (node 1): switched on -> fault' for every change\n"
    "of a drive's state, and runs until SIGINT or SIGTERM (exit 0).\n"
    "\n"
    "Each line on stdin 'press EXO BUTTON' or 'release EXO BUTTON' (EXO A or B,\n"
    "BUTTON red, blue, yellow or green) presses or releases a button of that exo's\n"
    "handle, as an operator does in run's button test, and prints\n"
    "'exodyad sim: exo A: handle: red pressed'. Green (the dead-man switch of the\n"
    "default description) starts held, the others released.\n"
    "\n"
    "options:\n"
    "  -a, --bus-a IF        exo A's drives and sensors (e.g. vcan0); required\n"
    "  -b, --bus-b IF        exo B's (e.g. vcan1); required, not the same as --bus-a\n"
    "      --imu-bus-a IF    exo A's IMU channel (default: on --bus-a)\n"
    "      --imu-bus-b IF    exo B's IMU channel (default: on --bus-b)\n"
    "  -s, --seed N          seed of every random process (default 1); same seed, same run\n"
    "  -d, --duration S      stop after S seconds (default: run until a signal)\n"
    "  -p, --period MS       control period of the plants in ms (default 3, the paper's\n"
    "                        333 Hz)\n"
    "  -u, --urdf FILE       the X2 model (default: hw/x2.urdf of the installation)\n"
    "      --supported-modes MASK\n"
    "                        every drive's 0x6502 supported drive modes, bit n-1 for\n"
    "                        mode n (default 0x3ED; 0x1ED: no cyclic synchronous torque)\n"
    "      --abort-connection-option N\n"
    "                        every drive's 0x6007 at power-on, what it does when the\n"
    "                        engine's heartbeat stops: 0 nothing, 1 fault (default),\n"
    "                        2 disable voltage, 3 quick stop\n"
    "      --abort-connection-fixed\n"
    "                        0x6007 is read only (a drive whose reaction cannot be set)\n"
    "  -h, --help            show this help and exit\n"
    "\n"
    "exit status: 0 after a signal or --duration, 1 when a bus cannot be opened or the\n"
    "model cannot be loaded, 2 for a usage error.\n";

volatile std::sig_atomic_t g_stop = 0;
void on_stop_signal(int) { g_stop = 1; }

int usage_error(const std::string& message) {
  std::fprintf(stderr, "exodyad sim: %s\n", message.c_str());
  std::fputs(kSimUsage, stderr);
  return kExitUsage;
}

struct SimOptions {
  std::string bus[2], imu_bus[2];
  std::uint64_t seed = 1;
  std::optional<double> duration;  // s
  double period_ms = 3.0;
  std::filesystem::path urdf;
  sim::X2Firmware firmware;  // both exos' drives
};

bool parse_number(const char* text, double& out) {
  char* end = nullptr;
  out = std::strtod(text, &end);
  return end != text && *end == '\0' && std::isfinite(out);
}

// The handle's buttons in their CANopen order (sim::Button).
constexpr const char* kButtonColors[] = {"red", "blue", "yellow", "green"};

// "press A red": the exo, the button and whether it is pressed; nullopt for anything else.
struct ButtonCommand {
  int exo = 0;
  sim::Button button = sim::Button::Red;
  bool pressed = false;
};
std::optional<ButtonCommand> parse_button_command(const std::string& line) {
  char verb[16] = {}, exo[8] = {}, color[16] = {}, extra[2] = {};
  if (std::sscanf(line.c_str(), "%15s %7s %15s %1s", verb, exo, color, extra) != 3)
    return std::nullopt;
  ButtonCommand c;
  const std::string v = verb, e = exo, b = color;
  if (v != "press" && v != "release") return std::nullopt;
  c.pressed = v == "press";
  if (e != "A" && e != "B") return std::nullopt;
  c.exo = e == "A" ? 0 : 1;
  for (int k = 0; k < 4; ++k)
    if (b == kButtonColors[k]) {
      c.button = static_cast<sim::Button>(k);
      return c;
    }
  return std::nullopt;
}

// The shipped model: beside an installed binary, else the build's source tree (data_hw_dir).
std::filesystem::path default_urdf() { return script::data_hw_dir() / "x2.urdf"; }

// The dyad's description. A --hw FILE option will replace the X2Config of each exo from the
// hardware description here (the hardware layer's loader); the channels stay the command line's.
sim::SimDyadConfig dyad_config(const SimOptions& o) {
  sim::SimDyadConfig c = sim::SimDyadConfig::defaults(o.urdf);
  c.seed = o.seed;
  c.control_period = o.period_ms / 1000.0;
  // The users stand while the engine starts up and zeroes the strain gauges unloaded, then
  // walk once their exo's torque is on (SimDyadConfig::walk_once_torque_on).
  for (auto& p : c.plant) p.walking = false;
  c.firmware = {o.firmware, o.firmware};
  for (int i = 0; i < 2; ++i) {
    c.hw[i].can_interface = o.bus[i];
    const bool separate = !o.imu_bus[i].empty() && o.imu_bus[i] != o.bus[i];
    c.hw[i].imu.separate_channel = separate;
    c.hw[i].imu_interface = separate ? o.imu_bus[i] : o.bus[i];
  }
  return c;
}

}  // namespace

int run_sim(int argc, char** argv) {
  enum { kImuA = 1000, kImuB, kModes, kAbortOption, kAbortFixed };
  static const option kLong[] = {
      {"bus-a", required_argument, nullptr, 'a'},
      {"bus-b", required_argument, nullptr, 'b'},
      {"imu-bus-a", required_argument, nullptr, kImuA},
      {"imu-bus-b", required_argument, nullptr, kImuB},
      {"seed", required_argument, nullptr, 's'},
      {"duration", required_argument, nullptr, 'd'},
      {"period", required_argument, nullptr, 'p'},
      {"urdf", required_argument, nullptr, 'u'},
      {"supported-modes", required_argument, nullptr, kModes},
      {"abort-connection-option", required_argument, nullptr, kAbortOption},
      {"abort-connection-fixed", no_argument, nullptr, kAbortFixed},
      {"help", no_argument, nullptr, 'h'},
      {nullptr, 0, nullptr, 0},
  };
  SimOptions o;
  int c;
  opterr = 0;
  while ((c = getopt_long(argc, argv, ":a:b:s:d:p:u:h", kLong, nullptr)) != -1) {
    double v = 0;
    switch (c) {
      case 'a':
        o.bus[0] = optarg;
        break;
      case 'b':
        o.bus[1] = optarg;
        break;
      case kImuA:
        o.imu_bus[0] = optarg;
        break;
      case kImuB:
        o.imu_bus[1] = optarg;
        break;
      case 's': {
        char* end = nullptr;
        errno = 0;
        const unsigned long long s = std::strtoull(optarg, &end, 0);
        if (end == optarg || *end != '\0' || errno != 0 || optarg[0] == '-')
          return usage_error(std::string("--seed: not a non-negative integer: '") + optarg + "'");
        o.seed = s;
        break;
      }
      case 'd':
        if (!parse_number(optarg, v) || v <= 0)
          return usage_error(std::string("--duration: must be a number of seconds > 0, got '") +
                             optarg + "'");
        o.duration = v;
        break;
      case 'p':
        if (!parse_number(optarg, v) || v < 0.5 || v > 100)
          return usage_error(std::string("--period: must be 0.5..100 ms, got '") + optarg + "'");
        o.period_ms = v;
        break;
      case 'u':
        o.urdf = optarg;
        break;
      case kModes: {
        char* end = nullptr;
        errno = 0;
        const unsigned long m = std::strtoul(optarg, &end, 0);
        if (end == optarg || *end != '\0' || errno != 0 || optarg[0] == '-' || m == 0 ||
            m > 0xFFFFFFFFul)
          return usage_error(
              std::string("--supported-modes: must be a nonzero 32-bit mask (e.g. 0x1ED), got '") +
              optarg + "'");
        o.firmware.supported_modes = static_cast<std::uint32_t>(m);
        break;
      }
      case kAbortOption:
        if (!parse_number(optarg, v) || v != std::floor(v) || v < 0 || v > 3)
          return usage_error(std::string("--abort-connection-option: must be 0, 1, 2 or 3, got '") +
                             optarg + "'");
        o.firmware.abort_connection_option = static_cast<std::int16_t>(v);
        break;
      case kAbortFixed:
        o.firmware.abort_connection_writable = false;
        break;
      case 'h':
        std::fputs(kSimUsage, stdout);
        return kExitOk;
      case ':':
        return usage_error(std::string("option ") + argv[optind - 1] + " needs an argument");
      default:
        return usage_error(std::string("unknown option '") + argv[optind - 1] + "'");
    }
  }
  if (optind < argc) return usage_error(std::string("unexpected argument '") + argv[optind] + "'");
  if (o.bus[0].empty() || o.bus[1].empty()) return usage_error("--bus-a and --bus-b are required");
  if (o.bus[0] == o.bus[1])
    return usage_error("--bus-a and --bus-b must differ (the exos use the same node ids)");
  for (int i = 0; i < 2; ++i)
    if (!o.imu_bus[i].empty() && (o.imu_bus[i] == o.bus[1 - i] || o.imu_bus[i] == o.imu_bus[1 - i]))
      return usage_error("an IMU bus must not be the other exo's bus or IMU bus");
  if (o.urdf.empty()) o.urdf = default_urdf();

  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  std::map<std::string, std::unique_ptr<can::SocketCanBus>> buses;
  std::unique_ptr<sim::SimDyad> dyad;
  const sim::SimDyadConfig config = dyad_config(o);
  try {
    std::array<sim::RealTimeChannels, 2> channels{};
    for (int i = 0; i < 2; ++i) {
      for (const std::string& name : {config.hw[i].can_interface, config.hw[i].imu_interface})
        if (!buses.count(name)) buses[name] = can::SocketCanBus::open(name);
      channels[i].main = buses[config.hw[i].can_interface].get();
      if (config.hw[i].imu.separate_channel)
        channels[i].imu = buses[config.hw[i].imu_interface].get();
    }
    dyad = sim::SimDyad::real_time(config, channels);
  } catch (const can::Error& e) {
    std::fprintf(stderr, "exodyad sim: %s\n", e.what());
    return kExitFailure;
  } catch (const model::ModelError& e) {
    std::fprintf(stderr, "exodyad sim: %s\n", e.what());
    return kExitFailure;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "exodyad sim: %s\n", e.what());
    return kExitFailure;
  }

  dyad->start();
  const auto t0 = std::chrono::steady_clock::now();
  std::string where;
  for (int i = 0; i < 2; ++i) {
    const devices::X2Config& h = config.hw[i];
    where += (i ? ", exo " : "exo ") + h.name + " on " + h.can_interface + " (IMU on " +
             h.imu_interface + ")";
  }
  std::printf(
      "exodyad sim: ready: %s, seed %llu, period %g ms, drives: 0x6502 0x%08X, 0x6007 %d%s\n",
      where.c_str(), static_cast<unsigned long long>(o.seed), o.period_ms,
      unsigned{o.firmware.supported_modes}, int{o.firmware.abort_connection_option},
      o.firmware.abort_connection_writable ? "" : " (read only)");
  std::fflush(stdout);

  // Drive states, polled (the nodes belong to the dyad's threads; drive_state() is atomic).
  std::array<std::array<canopen::Cia402State, devices::kJoints>, 2> shown{};
  const auto report_drive_states = [&] {
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < devices::kJoints; ++j) {
        const canopen::Cia402State now = dyad->nodes(i).drive_state(j);
        if (now == shown[i][j]) continue;
        std::printf("exodyad sim: exo %s: drive %s (node %u): %s -> %s\n",
                    config.hw[i].name.c_str(), devices::joint_name(j),
                    unsigned{config.hw[i].drive_nodes[j]}, canopen::to_string(shown[i][j]),
                    canopen::to_string(now));
        std::fflush(stdout);
        shown[i][j] = now;
      }
  };
  for (auto& exo : shown) exo.fill(canopen::Cia402State::NotReadyToSwitchOn);
  report_drive_states();

  // The operator's button lines on stdin, read as they come (stdin may be a terminal or a pipe
  // that never ends, or /dev/null).
  std::string typed;
  int line_number = 0;
  bool stdin_open = true;
  const auto read_button_lines = [&] {
    pollfd p{STDIN_FILENO, POLLIN, 0};
    while (stdin_open && ::poll(&p, 1, 0) > 0) {
      char buf[256];
      const ssize_t n = ::read(STDIN_FILENO, buf, sizeof buf);
      if (n <= 0) {
        stdin_open = false;
        break;
      }
      typed.append(buf, static_cast<std::size_t>(n));
    }
    for (std::size_t eol; (eol = typed.find('\n')) != std::string::npos;) {
      const std::string line = typed.substr(0, eol);
      typed.erase(0, eol + 1);
      ++line_number;
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      const std::optional<ButtonCommand> c = parse_button_command(line);
      if (!c) {
        std::fprintf(stderr,
                     "exodyad sim: stdin:%d: not 'press|release A|B red|blue|yellow|green': "
                     "'%s'\n",
                     line_number, line.c_str());
        continue;
      }
      dyad->set_button(c->exo, c->button, c->pressed);
      std::printf("exodyad sim: exo %s: handle: %s %s\n", config.hw[c->exo].name.c_str(),
                  kButtonColors[static_cast<int>(c->button)], c->pressed ? "pressed" : "released");
      std::fflush(stdout);
    }
  };

  while (!g_stop) {
    report_drive_states();
    read_button_lines();
    if (o.duration &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() >= *o.duration)
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  dyad->stop();
  const double ran = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::fprintf(stderr, "exodyad sim: stopped after %.1f s (%llu periods skipped)\n", ran,
               static_cast<unsigned long long>(dyad->overruns()));
  return kExitOk;
}

}  // namespace exodyad::cli
