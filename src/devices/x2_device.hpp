#pragma once
// The master side of one X2: a canopen::Master on the exo's main bus (drives, strain gauges,
// feet, handle) and the IMU exchange on its own channel (or the main one), SI units in and out.
//
// Start-up (blocking, wall clock, never inside a tick), in three steps so that two exos can be
// brought up together without one's drives starving for heartbeats while the other is
// configured (the master's heartbeat starts with the first tick, and a drive supervises it from
// its first beat on):
//   configure()  NMT reset communication, every node's boot-up (the error names each node that
//                did not answer), the drives' read-only checks (supported mode 0x6502, rated
//                torque 0x6076, a kept factory mapping, a kept 0x6007), then their set-up
//                through SDO, each value read back (x2_drive_setup.cpp: mode, PDO layout,
//                heartbeat producer, consumer 0x1016 on the master, 0x6007, 0x1029, 0x605A,
//                torque limit, 0x60C2 / 0x1006 in CST), sensor TPDOs and heartbeats, the IMU's
//                mode and first reply;
//   start(now)   NMT start of every node, heartbeat supervision from `now`, every drive asked
//                for Switched On (never further: enabling torque is an explicit enable());
//   ticks        until switched_on(); switch_on_status() names a drive that did not get there.
// start_up() runs all three for any number of devices on a StartupClock.
//
// Tick path (no allocation, no exception), per device, in the engine's order:
//   sync(now)                 SYNC on the main bus, then the IMU poll; in lockstep every
//                             answer is queued when this returns
//   read(deadline, now)       collect (real time: wait until all expected frames arrived or the
//                             deadline), decode into reading(), update missing counters, feed
//                             the drives' statusword, zeroing step, events
//   set_torque(nm) / requests
//   write(now)                RPDO per drive (controlword of its Cia402Drive, target torque
//                             only while Operation Enabled, else 0), own heartbeat, consumer
//                             timeouts, bus state; events
//   pop_event(e)              drain for the supervisor
#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "can/bus.hpp"
#include "canopen/cia402_drive.hpp"
#include "canopen/master.hpp"
#include "devices/technaid_imu.hpp"
#include "devices/x2_config.hpp"
#include "devices/x2_layout.hpp"
#include "devices/x2_reading.hpp"

namespace exodyad::devices {

using canopen::Time;

// What start-up needs from the engine's clock: the stepped clock advances by one control period
// per next_cycle(); a real clock sleeps until the next period.
class StartupClock {
 public:
  virtual ~StartupClock() = default;
  virtual Time now() const = 0;
  virtual Time next_cycle() = 0;
  virtual canopen::Duration period() const = 0;  // one control period (the SYNC period)
};

struct StartupResult {
  bool ok = true;
  bool pending = false;  // switch_on_status(): not there yet, still within the timeout
  std::string message;   // "X2 'A': node 18 (strain gauge, left knee) did not boot ..."
  std::vector<NodeId> failed_nodes;
  explicit operator bool() const { return ok; }
};

enum class ZeroingState : std::uint8_t { Idle, Running, Done };

class X2Device {
 public:
  // imu_bus: the IMU's channel when config.imu.separate_channel (required then), else ignored.
  // Validates the configuration (std::invalid_argument) and registers the PDOs (allocates).
  X2Device(const X2Config& config, can::Bus& main_bus, can::Bus* imu_bus = nullptr);
  ~X2Device();
  X2Device(const X2Device&) = delete;
  X2Device& operator=(const X2Device&) = delete;

  const X2Config& config() const { return config_; }
  canopen::Master& master() { return *master_; }

  // ---- start-up (blocking) ----
  // cycle_period: the SYNC period (0x60C2 and 0x1006 in cyclic synchronous torque).
  StartupResult configure(canopen::Duration cycle_period);
  void start(Time now);
  bool switched_on() const;
  // Pending (ok, empty message) until switched_on() or `timeout` after start(); then the drives
  // that are not in Switched On, with their state and statusword.
  StartupResult switch_on_status(Time now) const;
  static StartupResult start_up(std::span<X2Device* const> devices, StartupClock& clock);
  StartupResult start_up(StartupClock& clock);

  // ---- strain-gauge zeroing, driven tick by tick (unloaded, motors off) ----
  // Averages `cycles` received samples per gauge, then replaces the offsets.
  void start_strain_zeroing(std::uint32_t cycles);
  ZeroingState zeroing_state() const { return zeroing_; }
  const std::array<double, kJoints>& strain_offsets() const { return strain_offset_; }
  // Gauges whose samples were all identical during the last zeroing (possibly stuck; CORC
  // warns about the same).
  std::uint8_t zeroing_constant_mask() const { return zeroing_constant_; }
  // Asks configure() to end with the strain-gauge nodes' internal calibration (when
  // X2Config::strain_internal_calibration says they have one): an SDO upload of 0x7050:FF from
  // every gauge, then `settle` of wall time in which their values stand still, before any
  // heartbeat is supervised. For `exodyad calibrate strain`; call before configure().
  void request_strain_node_calibration(std::chrono::milliseconds settle) {
    strain_node_settle_ = settle;
  }
  // Every node's serial number as configure() read it (0x1018:04), in configuration order.
  const std::vector<NodeSerial>& serials() const { return serials_; }

  // ---- tick path ----
  void sync(Time now);
  // deadline: wall clock for real time; Clock::time_point::min() = do not wait (lockstep).
  const X2Reading& read(can::Clock::time_point deadline, Time now);
  const X2Reading& reading() const { return reading_; }
  // Motor torque commands, Nm, anatomical; saturated to the drive's int16 range at write();
  // a non-finite value is sent as 0. Applied only to drives in Operation Enabled.
  void set_torque(const std::array<double, kJoints>& nm) { torque_cmd_ = nm; }
  void write(Time now);

  // Explicit CiA 402 requests for all drives (or one joint). Never called by start-up beyond
  // Switched On. Returns per drive whether the request was accepted.
  using Requests = std::array<canopen::Cia402Request, kJoints>;
  Requests request(canopen::Cia402Goal goal, Time now);
  canopen::Cia402Request request(int joint, canopen::Cia402Goal goal, Time now);
  Requests enable(Time now) { return request(canopen::Cia402Goal::OperationEnabled, now); }
  Requests disable(Time now) { return request(canopen::Cia402Goal::SwitchedOn, now); }
  Requests fault_reset(Time now) { return request(canopen::Cia402Goal::FaultReset, now); }
  const canopen::Cia402Drive& drive(int joint) const { return *drives_[joint]; }

  bool pop_event(X2Event& out) { return events_.pop(out); }
  std::uint64_t events_dropped() const { return events_.dropped(); }

 private:
  struct NodeEntry {
    NodeId node;
    NodeRole role;
    int index;
    bool configured;  // configured through SDO (and so supervised)
  };
  void route(const can::Frame& f, Time now);
  void drain_main(Time now);
  bool main_arrived() const;
  bool imu_arrived() const;
  void decode(Time now);
  void update_missing(Time now);
  void zeroing_step();
  void drain_master_events();
  void check_bus_state(Time now);
  void push(X2EventKind kind, Time now, NodeId node, std::uint32_t value = 0);
  StartupResult configure_drives(canopen::Duration cycle_period);
  StartupResult configure_sensors();
  StartupResult configure_imu();
  StartupResult boot_all();
  StartupResult read_serials();
  StartupResult calibrate_strain_nodes();
  StartupResult sdo_failure(NodeId node, const canopen::SdoResult& r) const;
  std::string prefix() const;

  X2Config config_;
  can::Bus& main_bus_;
  can::Bus* imu_bus_;  // nullptr: the IMU (if any) is on the main bus
  std::unique_ptr<canopen::Master> master_;
  std::array<std::unique_ptr<canopen::Cia402Drive>, kJoints> drives_;
  std::vector<NodeEntry> nodes_;  // every CANopen node of the exo, in configuration order
  std::vector<NodeSerial> serials_;
  std::optional<std::chrono::milliseconds> strain_node_settle_;

  // A drive's PDOs registered with the master, in its layout's order, and where each object
  // the tick reads or writes sits in them.
  struct DrivePdos {
    static constexpr int kMax = 4;
    std::array<canopen::ReceivePdo*, kMax> in{};    // its TPDOs
    std::array<canopen::TransmitPdo*, kMax> out{};  // its RPDOs
    int inputs = 0, outputs = 0;
    MappedAt statusword, torque, position, velocity, controlword, target;
  };
  bool pdos_arrived(const DrivePdos& d, const MappedAt& a, const MappedAt& b) const;

  // PDOs registered with the master.
  std::array<DrivePdos, kJoints> drive_pdos_{};
  std::array<canopen::ReceivePdo*, kJoints> strain_pdo_{};
  std::array<canopen::ReceivePdo*, kFeet> foot_pdo_{};
  canopen::ReceivePdo* handle_pdo_ = nullptr;
  technaid::ReplyAssembler imu_;

  X2Reading reading_;
  X2EventQueue events_;
  std::array<double, kJoints> torque_cmd_{};
  std::array<double, kJoints> strain_offset_{};

  ZeroingState zeroing_ = ZeroingState::Idle;
  std::uint32_t zeroing_cycles_ = 0;
  std::array<std::uint32_t, kJoints> zeroing_count_{};
  std::array<double, kJoints> zeroing_sum_{};
  std::array<std::int32_t, kJoints> zeroing_first_{};
  std::uint8_t zeroing_constant_ = 0, zeroing_varied_ = 0;

  std::uint32_t fault_slots_ = 0;  // slots in PdoMissingFault
  bool started_ = false;
  std::uint8_t switch_on_requested_ = 0;  // bit per drive
  std::uint8_t fault_reset_sent_ = 0;     // bit per drive: found in Fault by start()
  std::uint64_t imu_malformed_seen_ = 0;
  Time started_at_{};
  std::uint64_t cycle_ = 0;
};

}  // namespace exodyad::devices
