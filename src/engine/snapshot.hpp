#pragma once
// The live state the loop publishes after every tick, and the seqlock it is published through:
// the loop never blocks or waits for readers, readers (the script thread, a status line, tests)
// retry until they copied a consistent snapshot.
#include <array>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "canopen/cia402.hpp"
#include "engine/supervisor.hpp"
#include "model/gait.hpp"

namespace exodyad::engine {

enum class TorqueState : std::uint8_t {
  kDisabled,  // drives at Switched On, zero torque, controller in transparency (not rendering)
  kEnabling,  // enable requested, waiting for Operation Enabled
  kEnabled,   // WECC's commands reach the drives
  kStopped,   // stopped by the supervisor or an abort; enable_torque() again after recovery
};
const char* to_string(TorqueState s);

// A handle button as the operator sees it: not configured on this exo (the description's
// handle.present, handle.dead_man_button or handle.estop_button), or pressed or released as the
// last handle PDO said.
enum class ButtonState : std::uint8_t { kAbsent, kReleased, kPressed };
const char* to_string(ButtonState s);  // "none", "released", "pressed"

struct ExoSnapshot {
  model::GaitState gait;
  std::array<double, 5> q{}, qd{};          // rad, rad/s: [pitch, hip_L, knee_L, hip_R, knee_R]
  std::array<double, 5> tau_int{};          // Nm, estimated interaction torque
  std::array<double, 5> tau_int_desired{};  // Nm, what WECC rendered this tick (0: decoupled)
  std::array<double, 4> tau_int_rms{};      // Nm, RMS of tau_int over the last second, joints
  std::array<double, 4> motor_torque{};     // Nm, the command written this tick
  // Applied (ramped) gains of the coupling channel acting on this user.
  std::array<double, 4> coupling_k{}, coupling_c{}, coupling_q0{};  // Nm/rad, Nm s/rad, rad
  std::array<double, 2> task_k{}, task_c{}, task_r0{};              // N/m, N s/m, m
  // WECC.
  std::uint8_t wecc_status = 0;  // control::QpStatus
  std::uint16_t wecc_iterations = 0;
  bool wecc_feasible = true, wecc_fallback = false;
  std::array<std::uint8_t, 4> active_limits{};  // control::LimitBit per joint
  // Gait events since the session began, [left, right].
  std::array<std::uint64_t, 2> heel_strikes{};
  // Drives and safety.
  std::array<canopen::Cia402State, 4> drive_state{};
  TorqueState torque = TorqueState::kDisabled;
  bool stopped = false;             // stopped by the supervisor (level 2 or 3)
  bool state_held = false;          // this tick's estimate repeats the last one (a PDO was missing)
  std::uint32_t missing_mask = 0;   // devices::PdoSlot bits missing this tick
  std::uint64_t missing_total = 0;  // slot-ticks missed since start-up
  std::uint64_t held_ticks = 0;     // ticks whose estimate was held
  std::uint32_t faults = 0;         // FaultKind bits latched for this exo
  // The handle: the dead-man switch (pressed = held) and the e-stop.
  ButtonState dead_man = ButtonState::kAbsent, estop = ButtonState::kAbsent;
};

struct Snapshot {
  std::uint64_t version = 0;  // ticks published (0: nothing yet)
  std::int64_t tick = -1;     // tick index since the session started
  double time = 0;            // s since the session started (engine clock)
  std::int32_t trial = 0;     // 1-based, 0 between trials
  char trial_name[96] = {};
  double trial_time = 0;  // s since the current trial began
  bool started_up = false;
  bool torque_enabled = false;   // both exos kEnabled
  bool coupling_active = false;  // the coupling is stepped (both enabled, not dropped)
  bool coupling_ramping = false;
  bool coupling_idle = true;       // no coupling torque and none ramping in
  bool end_trial_pending = false;  // the coupling ramps out before the trial ends
  bool aborting = false;
  std::uint64_t commands_applied = 0;
  std::uint64_t commands_rejected = 0;  // refused in the tick (e.g. a trial while faulted)
  char last_refusal[160] = {};          // why the last refused command was refused
  // Safety.
  Reaction level = Reaction::kNone;
  std::uint32_t faults = 0;  // FaultKind bits latched for the dyad (any exo)
  std::uint64_t total_faults = 0;
  // Clock.
  std::uint64_t late_ticks = 0, overruns = 0, skipped_periods = 0;
  // Log.
  bool log_failed = false;
  std::uint64_t rows_pushed = 0, events_pushed = 0, log_dropped = 0;
  // Timing of the last tick (wall clock), us: the whole tick, and the part spent in SYNC's send
  // (which includes the simulated plants in lockstep mode).
  double tick_us = 0, sync_us = 0;
  ExoSnapshot exo[2];
};

// Single writer, any number of readers. T is copied as 64-bit words through relaxed atomics
// between two stores of the sequence number, so a reader never reads a torn value it keeps.
template <typename T>
class Seqlock {
  static_assert(std::is_trivially_copyable_v<T>);
  static constexpr std::size_t kWords = (sizeof(T) + 7) / 8;

 public:
  Seqlock() { store(T{}); }

  void store(const T& value) noexcept {
    std::uint64_t words[kWords] = {};
    std::memcpy(words, &value, sizeof(T));
    const std::uint64_t s = seq_.load(std::memory_order_relaxed);
    seq_.store(s + 1, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_release);
    for (std::size_t i = 0; i < kWords; ++i) words_[i].store(words[i], std::memory_order_relaxed);
    seq_.store(s + 2, std::memory_order_release);
  }

  T load() const noexcept {
    std::uint64_t words[kWords];
    for (;;) {
      const std::uint64_t s1 = seq_.load(std::memory_order_acquire);
      if (s1 & 1u) continue;
      for (std::size_t i = 0; i < kWords; ++i) words[i] = words_[i].load(std::memory_order_relaxed);
      std::atomic_thread_fence(std::memory_order_acquire);
      if (seq_.load(std::memory_order_relaxed) == s1) break;
    }
    T out;
    std::memcpy(&out, words, sizeof(T));
    return out;
  }

 private:
  std::atomic<std::uint64_t> seq_{0};
  std::array<std::atomic<std::uint64_t>, kWords> words_{};
};

}  // namespace exodyad::engine
