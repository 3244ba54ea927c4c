#pragma once
// One simulated X2's CAN nodes as real CANopen slaves: 4 CiA 402 drives, 4
// strain-gauge nodes, 2 foot-sensor nodes, the handle, and the backpack IMU's raw-CAN responder,
// around one SimulatedExo. Ids, PDO layout and unit conversions come from the same
// devices::X2Config the master uses (devices/units.hpp, devices/x2_layout.hpp), so the two sides
// cannot drift apart.
//
// The nodes power on in their factory state, not in the master's configuration (X2Firmware):
// drives with a vendor-like object dictionary (the PDO layout CORC uses on the X2's Copley
// drives, no heartbeat configured, the supported modes of 0x6502, 0x6007, 0x6076), sensor nodes
// and the handle transmitting their TPDO on their own (event-driven) as CORC receives them
// without configuring them. Whatever the master needs beyond that it must write, and the nodes
// answer it as CiA 301 / 402 say (aborts for a missing object, a read-only one, a value out of
// range, a mapping changed out of order or while operational).
//
// Drives: CiA 402 state machine (canopen::Cia402Device), profile torque (4) or cyclic
// synchronous torque (10). The plant gets the target torque 0x6071, limited by 0x6072 (and in
// profile torque ramped by 0x6087 when it is set), only while the drive is in Operation
// Enabled, zero otherwise (quick stop: zero torque, the stop is done at once). A drive whose
// heartbeat consumer (0x1016, configured by the master) loses the master reacts as its 0x6007
// says: fault (the factory default), disable voltage, quick stop, or nothing.
//
// Two modes:
//  - Lockstep: X2Nodes is the FrameSink of the exo's main VirtualBus (all its nodes behind one
//    sink endpoint). On each SYNC the plant advances one control period with the last commanded
//    torques, the sensors are written into the nodes' objects, then the SYNC reaches the nodes
//    and their TPDOs go out, all before the master's send() returns. Deterministic.
//  - RealTime: a runner thread hands received frames to handle() and calls advance() once per
//    control period of the wall clock: the plant moves with real time whether or not SYNCs come,
//    and a SYNC only triggers the TPDOs of the latest sample.
// Single-threaded like SlaveNode: everything from one thread, except the IMU responder, which
// may serve its own channel from another thread (its sample is handed over under a mutex).
//
// Fault injection (exodyad-safety(7)): a node's heartbeat suppressed, a node silenced, an EMCY, a
// drive fault, random frame loss (seeded, deterministic) and burst loss; sensor faults are the
// SimulatedExo's; bus-off is injected on VirtualBus endpoints (SimDyad::inject_bus_state).
#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "can/bus.hpp"
#include "can/virtual_bus.hpp"
#include "canopen/slave_node.hpp"
#include "devices/technaid_imu.hpp"
#include "devices/x2_config.hpp"
#include "sim/rng.hpp"
#include "sim/simulated_exo.hpp"

namespace exodyad::sim {

using canopen::NodeId;
using canopen::Time;

enum class NodesMode : std::uint8_t { Lockstep, RealTime };

// What the simulated nodes are at power-on: the firmware a lab receives them with.
struct X2Firmware {
  // Drives' 0x6502: pp, pv, tq, hm, ip, csp, csv, cst (bit n-1 for mode n); a drive without cst
  // (mode 10) is 0x000001ED.
  std::uint32_t supported_modes = 0x000003ED;
  std::int16_t abort_connection_option = 1;  // 0x6007 at power-on (0 no action .. 3 quick stop)
  bool abort_connection_writable = true;     // false: 0x6007 is read only
  // 0x6076 in mNm; 0: the description's drives[j].motor_rated_torque (what it expects).
  std::uint32_t motor_rated_torque_mnm = 0;
  // The drives refuse PDO configuration while NMT Operational (0x08000022), as CiA 301 allows.
  bool pdo_changes_in_operational = false;
  // The sensors' and the handle's own TPDO: event-driven (0xFF), sent when a value changes and
  // at least every this many ms.
  std::uint16_t sensor_event_timer_ms = 1;
};
// The drives' factory PDOs: CORC's layout on the X2's Copley drives (CORC Drive.h,
// TPDO_MappedObjects / RPDO_MappedObjects; CopleyDrive.cpp maps no digital output): TPDO1
// statusword, TPDO2 position + velocity actual, TPDO3 torque actual, all on every SYNC; RPDO1
// controlword, RPDO4 target torque, both applied on arrival (0xFF).
void set_factory_drive_pdos(canopen::SlaveNode& drive);

// Makes the plant's sensor quantization that of the hardware description (encoder, velocity
// and torque units, strain-gauge resolution), so values the nodes encode are exact.
void match_sensors_to(const devices::X2Config& hw, SensorConfig& sensors);

class X2Nodes;

// The IMU's side of the Technaid exchange (devices/technaid_imu.hpp): answers a poll with the
// latest sample; 's' stops the capture (no answers), 'K' starts quaternion + gyro (the default).
class ImuResponder final : public can::FrameSink {
 public:
  ImuResponder(const devices::ImuConfig& config, X2Nodes& owner);
  void connect(can::Bus& bus) { bus_ = &bus; }
  void on_frame(const can::Frame& f) override;
  bool handle(const can::Frame& f);  // true if the frame was the IMU's
  void set_sample(const devices::technaid::ImuSample& s);
  bool capturing() const { return capturing_; }
  std::uint64_t replies() const { return replies_; }

 private:
  devices::ImuConfig config_;
  X2Nodes& owner_;
  can::Bus* bus_ = nullptr;
  std::mutex mutex_;
  devices::technaid::ImuSample sample_;
  std::atomic<bool> capturing_{true};
  std::uint64_t replies_ = 0;
};

class X2Nodes final : public can::FrameSink {
 public:
  // `exo` and `clock` must outlive this. seed: the frame-loss generator.
  X2Nodes(const devices::X2Config& hw, SimulatedExo& exo, const canopen::TimeSource& clock,
          NodesMode mode, std::uint64_t seed, const X2Firmware& firmware = {});
  ~X2Nodes() override;
  X2Nodes(const X2Nodes&) = delete;
  X2Nodes& operator=(const X2Nodes&) = delete;

  // main: where the nodes send (for a sink endpoint: what VirtualBus::attach returned). imu: the
  // IMU's own channel, nullptr when it shares the main bus (hw.imu.separate_channel false).
  void connect(can::Bus& main, can::Bus* imu);
  ImuResponder& imu() { return *imu_; }
  // Power on: every node boots (boot-up frames) into pre-operational.
  void power_on(Time now);

  // A frame from the main bus (lockstep: on_frame with the clock's time).
  void on_frame(const can::Frame& f) override { handle(f, clock_.now()); }
  void handle(const can::Frame& f, Time now);
  // RealTime: one control period of the wall clock passed: step the plant, sample the sensors
  // into the objects, run the nodes' timers.
  void advance(Time now);
  // The nodes' time-driven work only (heartbeats, consumer timeouts, fault reactions), for a
  // lockstep test in which the master stopped sending SYNC.
  void tick(Time now);

  // ---- inspection ----
  const devices::X2Config& hw() const { return hw_; }
  SimulatedExo& exo() { return exo_; }
  canopen::SlaveNode& drive(int joint) { return *nodes_[joint]; }
  canopen::SlaveNode& node(NodeId id);  // std::invalid_argument for an id not on this exo
  // The torque the plant was given in the last step (Nm, anatomical, before its saturation).
  const Vec4& applied_torque() const { return applied_; }
  std::uint64_t steps() const { return steps_; }
  std::uint64_t frames_dropped() const { return dropped_.load(); }
  // Each drive's CiA 402 state as of the last frame, period or timer run handled; readable from
  // any thread (in real time the runner thread owns the nodes), e.g. to report drive faults.
  canopen::Cia402State drive_state(int joint) const {
    return drive_state_.at(joint).load(std::memory_order_relaxed);
  }

  // ---- fault injection ----
  void suppress_heartbeat(NodeId id, bool on) { node(id).suppress_heartbeat(on); }
  void silence_node(NodeId id, bool on) { node(id).drop_outgoing(on); }
  void raise_emcy(NodeId id, std::uint16_t code, std::uint8_t error_register);
  // EMCY and the drive's fault reaction to Fault (persistent: a fault reset is refused until
  // clear_drive_fault).
  void raise_drive_fault(int joint, std::uint16_t code, bool persistent = false);
  void clear_drive_fault(int joint);
  // Every outgoing frame of this exo (all nodes and the IMU) is lost with this probability.
  void set_random_frame_loss(double probability);
  // All frames of `node` (0: of every node and the IMU) are lost during the next `cycles`
  // control periods (SYNCs in lockstep, advance() calls in real time).
  void lose_frames(std::uint32_t cycles, NodeId node = 0);
  void set_imu_silent(bool on) { imu_silent_ = on; }

  // Called by the nodes' transmit gates and the IMU responder: does this frame reach the bus?
  bool pass(NodeId from, bool imu);

 private:
  class Gate;
  void step_plant(Time now);
  void write_objects();
  Vec4 commanded_torque(Time now);
  void count_cycle();
  void publish_drive_states();
  canopen::SlaveNode& drive_node(int joint, const char* what);

  devices::X2Config hw_;
  SimulatedExo& exo_;
  const canopen::TimeSource& clock_;
  NodesMode mode_;
  // Drives 0..3, strain gauges 4..7, feet 8..9, handle 10 (if present).
  std::vector<std::unique_ptr<canopen::SlaveNode>> nodes_;
  std::vector<std::unique_ptr<Gate>> gates_;
  std::unique_ptr<ImuResponder> imu_;
  can::Bus* imu_bus_ = nullptr;
  Vec4 applied_ = Vec4::Zero();
  std::array<double, devices::kJoints> ramped_units_{};  // profile torque with a 0x6087 slope
  Time last_step_{};
  std::uint64_t steps_ = 0;

  Rng main_rng_, imu_rng_;
  std::atomic<double> loss_probability_{0.0};
  std::atomic<std::uint32_t> burst_cycles_{0};
  std::atomic<NodeId> burst_node_{0};
  std::atomic<bool> imu_silent_{false};
  std::atomic<std::uint64_t> dropped_{0};
  std::array<std::atomic<canopen::Cia402State>, devices::kJoints> drive_state_{};
};

}  // namespace exodyad::sim
