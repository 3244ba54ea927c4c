#pragma once
// The simulated dyad on CAN: two SimulatedExo with their users, each behind its
// X2Nodes, on one main channel per exo and optionally one IMU channel per exo.
//
//  - Lockstep (SimDyad::lockstep): the nodes are sink endpoints of in-process VirtualBuses; the
//    plant advances one control period on each SYNC and every answer is queued before the
//    master's send() returns. Same seed, same frames. The caller's clock (a TimeSource, the
//    engine's stepped clock) time-stamps the nodes' timers.
//  - Real time (SimDyad::real_time): on SocketCAN (vcan, can) or queued VirtualBus endpoints,
//    with one thread per exo (plus one per separate IMU channel) that paces the plant with the
//    wall clock: it advances every control period whether or not SYNCs arrive, so an engine
//    that is killed leaves drives whose heartbeat consumer times out and which stop by
//    themselves. Falling behind by more than kMaxCatchUp periods skips rather than bursts.
#include <array>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <thread>
#include <vector>

#include "can/bus.hpp"
#include "can/virtual_bus.hpp"
#include "canopen/slave_node.hpp"
#include "devices/bus_frames.hpp"
#include "devices/x2_config.hpp"
#include "sim/simulated_exo.hpp"
#include "sim/user_profile.hpp"
#include "sim/x2_nodes.hpp"

namespace exodyad::sim {

struct SimDyadConfig {
  std::array<devices::X2Config, 2> hw;  // exo A, exo B (names "A", "B")
  std::array<UserProfile, 2> users;     // the paper's users A and B by default
  // The plants; urdf must be set. At construction the sensor quantization is matched to `hw`
  // (match_sensors_to), the control period set from below and the seeds derived from `seed`.
  std::array<SimulatedExoConfig, 2> plant;
  std::uint64_t seed = 1;
  double control_period = 0.003;         // s, the paper's 333 Hz
  std::array<X2Firmware, 2> firmware{};  // what each exo's nodes are at power-on
  // Real time: a user whose plant starts standing (plant[i].walking false) starts walking once
  // all four of his exo's drives are in operation enabled, as a person in an X2 waits for its
  // torque. (Lockstep leaves starting to the caller: the engine knows when start-up is done.)
  bool walk_once_torque_on = true;

  // The default dyad: hw defaults, paper users A and B, the plants on `urdf`.
  static SimDyadConfig defaults(const std::filesystem::path& urdf);
  void validate() const;  // std::invalid_argument naming the field
};

// Lockstep channels of one exo; imu nullptr: the IMU shares `main` (hw.imu.separate_channel must
// then be false).
struct LockstepChannels {
  can::VirtualBus* main = nullptr;
  can::VirtualBus* imu = nullptr;
};
// Real-time channels of one exo (Bus objects the caller owns; they must outlive the dyad).
struct RealTimeChannels {
  can::Bus* main = nullptr;
  can::Bus* imu = nullptr;
};

class SimDyad {
 public:
  static constexpr int kMaxCatchUp = 10;

  // The buses must outlive the dyad. The nodes power on at once (boot-up frames).
  static std::unique_ptr<SimDyad> lockstep(const SimDyadConfig& config,
                                           const std::array<LockstepChannels, 2>& channels,
                                           const canopen::TimeSource& clock);
  // Not running until start(); the nodes power on in start().
  static std::unique_ptr<SimDyad> real_time(const SimDyadConfig& config,
                                            const std::array<RealTimeChannels, 2>& channels);
  ~SimDyad();
  SimDyad(const SimDyad&) = delete;
  SimDyad& operator=(const SimDyad&) = delete;

  const SimDyadConfig& config() const { return config_; }
  SimulatedExo& exo(int i) { return *exos_.at(i); }
  X2Nodes& nodes(int i) { return *nodes_.at(i); }

  // Lockstep: the nodes' timers at the clock's time without a SYNC (a test whose master died).
  void poll();
  // Lockstep fault injection: the fault-confinement state of the nodes' endpoint on a channel
  // (BusOff: they can neither send nor receive).
  void inject_bus_state(int exo, devices::Channel channel, can::BusState state);

  // The operator at a handle (exodyad sim's stdin), from the thread that owns the dyad: a
  // running real-time exo applies it at its next period (its thread samples the buttons), a
  // lockstep one or one not yet started at once.
  void set_button(int exo, Button button, bool pressed);

  // Real time.
  void start();
  void stop();  // joins the threads; idempotent
  bool running() const { return running_; }
  std::uint64_t overruns() const { return overruns_; }  // periods skipped, both exos
  // Real time: user i stands until his exo's torque is on (walk_once_torque_on).
  bool waiting_for_torque(int i) const { return waiting_for_torque_.at(i).load(); }

 private:
  class WallClock;
  SimDyad(const SimDyadConfig& config, const canopen::TimeSource* clock);
  void build();
  void run_main(int exo);
  void run_imu(int exo);

  SimDyadConfig config_;
  std::unique_ptr<WallClock> wall_clock_;
  const canopen::TimeSource* clock_ = nullptr;
  std::array<std::unique_ptr<SimulatedExo>, 2> exos_;
  std::array<std::unique_ptr<X2Nodes>, 2> nodes_;
  // Lockstep endpoints (destroyed before the nodes they deliver to).
  std::array<std::unique_ptr<can::VirtualBus::Endpoint>, 2> main_ep_, imu_ep_;
  // Real time.
  std::array<RealTimeChannels, 2> rt_{};
  std::vector<std::thread> threads_;
  std::atomic<bool> stop_{false};
  bool running_ = false;
  std::atomic<std::uint64_t> overruns_{0};
  std::array<std::atomic<bool>, 2> waiting_for_torque_{};  // set by start(), cleared by run_main
  // set_button's buttons per exo (bit per Button), and what waits for the exo's thread:
  // kButtonsPending | the buttons, 0 when nothing is new.
  static constexpr std::uint8_t kButtonsPending = 0x80;
  std::array<std::uint8_t, 2> buttons_{};
  std::array<std::atomic<std::uint8_t>, 2> buttons_mailbox_{};
};

}  // namespace exodyad::sim
