// Faults through the whole engine (simulated dyad, stepped clock): missing PDOs are counted and
// held (never used silently), a burst becomes a fault that drops the coupling on both exos in
// the very tick it is detected; a NaN in one exo's reading stops that exo and decouples the
// partner in the same tick; a failing log stops the session safely; abort ramps down, then
// stops; recovery is explicit.
#include <gmock/gmock.h>

#include <cmath>
#include <limits>

#include "engine_session.hpp"

namespace exodyad::engine::testing {
namespace {

using ::testing::HasSubstr;

bool all_zero(const std::array<double, 5>& v) {
  for (double x : v)
    if (x != 0.0) return false;
  return true;
}

// Start-up, torque on, the hard coupling fully ramped in.
void start_coupled(Rig& rig) {
  rig.start();
  ASSERT_TRUE(rig.engine->set_coupling(joint_coupling(70, 10)));
  rig.engine->run_until(rig.engine->now() + 3);
  ASSERT_EQ(rig.engine->snapshot().exo[0].coupling_k[0], 70.0);
}

TEST(EngineFaults, MissingPdosAreCountedAndABurstDecouplesBothInTheSameTick) {
  LoggedSession session;
  Rig rig(sim_config(), session.writer.get());
  start_coupled(rig);
  Engine& e = *rig.engine;
  const std::uint32_t bound = e.config().exo[0].hw.max_missing_cycles;  // 3
  ASSERT_EQ(bound, 3u);
  const devices::NodeId gauge = e.config().exo[0].hw.strain_nodes[1];  // A's left knee gauge

  // A short loss (the bound itself): counted, the estimate held on those ticks, no fault.
  const Snapshot before = e.snapshot();
  rig.dyad().nodes(0).lose_frames(bound, gauge);
  for (std::uint32_t k = 0; k < bound; ++k) {
    e.run_ticks(1);
    const Snapshot s = e.snapshot();
    EXPECT_TRUE(s.exo[0].state_held) << k;
    EXPECT_EQ(s.exo[0].missing_mask, 1u << (devices::kSlotStrain + 1));
    EXPECT_FALSE(s.exo[1].state_held);
  }
  e.run_ticks(1);
  Snapshot s = e.snapshot();
  EXPECT_FALSE(s.exo[0].state_held);
  EXPECT_EQ(s.exo[0].missing_total - before.exo[0].missing_total, bound);
  EXPECT_EQ(s.exo[0].held_ticks - before.exo[0].held_ticks, bound);
  EXPECT_EQ(s.faults, 0u);
  EXPECT_TRUE(s.coupling_active);

  // A burst: on the tick the gauge has been missing for bound + 1 ticks, the fault is raised and
  // both exos' desired interaction torque is zero in that same tick; A stops, B is decoupled.
  rig.dyad().nodes(0).lose_frames(20, gauge);
  std::int64_t fault_tick = -1;
  for (std::uint32_t k = 1; k <= bound + 1; ++k) {
    const Snapshot prev = e.snapshot();
    e.run_ticks(1);
    s = e.snapshot();
    if (k <= bound) {
      ASSERT_EQ(s.faults, 0u) << k;
      ASSERT_TRUE(s.coupling_active);
      continue;
    }
    fault_tick = s.tick;
    EXPECT_FALSE(all_zero(prev.exo[1].tau_int_desired));  // coupled up to the tick before
    EXPECT_EQ(s.level, Reaction::kStopExo);
    EXPECT_EQ(s.exo[0].faults, 1u << static_cast<int>(FaultKind::kPdoMissing));
    EXPECT_TRUE(all_zero(s.exo[0].tau_int_desired));
    EXPECT_TRUE(all_zero(s.exo[1].tau_int_desired));
    EXPECT_FALSE(s.coupling_active);
    EXPECT_TRUE(s.exo[0].stopped);
    EXPECT_EQ(s.exo[0].torque, TorqueState::kStopped);
    EXPECT_EQ(s.exo[0].motor_torque, (std::array<double, 4>{0, 0, 0, 0}));
    EXPECT_FALSE(s.exo[1].stopped);
    EXPECT_EQ(s.exo[1].torque, TorqueState::kEnabled);  // B keeps transparency
  }
  // A's drives are back at Switched On within a few ticks; B's stay enabled.
  e.run_ticks(3);
  for (int j = 0; j < 4; ++j) {
    EXPECT_EQ(EngineTester::device(e, 0).drive(j).state(), canopen::Cia402State::SwitchedOn);
    EXPECT_EQ(EngineTester::device(e, 1).drive(j).state(), canopen::Cia402State::OperationEnabled);
  }
  EXPECT_EQ(rig.dyad().nodes(0).applied_torque(), model::Vec4::Zero());
  // Latched: a new coupling is refused until the operator recovers.
  ASSERT_TRUE(e.set_coupling(joint_coupling(30, 4)));
  e.run_ticks(1);
  EXPECT_EQ(e.snapshot().commands_rejected, 1u);
  EXPECT_FALSE(e.snapshot().coupling_active);

  ASSERT_TRUE(session.writer->close());
  const auto events = read_events(session.dir());
  bool fault = false, reaction = false;
  for (const log::Event& ev : events) {
    if (ev.kind == log::EventKind::Fault && ev.tick == fault_tick) {
      fault = true;
      EXPECT_EQ(ev.exo, 0);
      EXPECT_THAT(ev.text, HasSubstr("pdo_missing: strain gauge, left knee"));
    }
    if (ev.kind == log::EventKind::SafetyReaction && ev.tick == fault_tick &&
        std::string(ev.text).find("level 2") == 0) {
      reaction = true;
      EXPECT_THAT(ev.text, HasSubstr("exo A stopped"));
      EXPECT_THAT(ev.text, HasSubstr("exo B decoupled"));
    }
  }
  EXPECT_TRUE(fault);
  EXPECT_TRUE(reaction);
  // The rows of the fault tick say the same: both desired torques zero.
  const auto idle = read_rows(session.dir() / "idle.csv");
  int seen = 0;
  for (const log::TickRow& r : idle)
    if (r.tick == fault_tick) {
      ++seen;
      for (double v : r.tau_int_desired) EXPECT_EQ(v, 0.0);
    } else if (r.tick == fault_tick - 1) {
      EXPECT_GT(std::abs(r.coupling_k[0]), 0.0);
    }
  EXPECT_EQ(seen, 2);
}

TEST(EngineFaults, NaNInOneReadingStopsThatExoAndDecouplesThePartnerInTheSameTick) {
  struct InjectNaN final : TickProbe {
    void after_read(int exo, devices::X2Reading& r) override {
      if (armed && exo == 1) r.qd[2] = std::numeric_limits<double>::quiet_NaN();
    }
    bool armed = false;
  } probe;
  Rig rig(sim_config(), nullptr, &probe);
  start_coupled(rig);
  Engine& e = *rig.engine;
  const Snapshot prev = e.snapshot();
  EXPECT_FALSE(all_zero(prev.exo[0].tau_int_desired));
  probe.armed = true;  // one tick with a NaN in B's right hip velocity
  e.run_ticks(1);
  probe.armed = false;
  const Snapshot s = e.snapshot();
  EXPECT_EQ(s.level, Reaction::kStopExo);
  EXPECT_EQ(s.exo[1].faults, 1u << static_cast<int>(FaultKind::kNonFinite));
  EXPECT_TRUE(s.exo[1].stopped);
  EXPECT_FALSE(s.exo[0].stopped);
  EXPECT_TRUE(all_zero(s.exo[0].tau_int_desired));  // A decoupled in the same tick
  EXPECT_TRUE(all_zero(s.exo[1].tau_int_desired));
  EXPECT_EQ(s.exo[1].motor_torque, (std::array<double, 4>{0, 0, 0, 0}));
  EXPECT_EQ(s.exo[0].torque, TorqueState::kEnabled);
  for (double v : s.exo[0].motor_torque) EXPECT_TRUE(std::isfinite(v));
  // The NaN never reached the estimate: B's state held its last value.
  for (double v : s.exo[1].qd) EXPECT_TRUE(std::isfinite(v));
  e.run_ticks(100);
  EXPECT_EQ(e.snapshot().level, Reaction::kStopExo);  // latched although the readings are fine
}

// A fault found in B's WECC output after A's first solve decouples A in the same tick, and A is
// solved again without the coupling. That second solve is bounded around the command A's drives
// were sent in the tick before, not around its own unsent first answer: on the decoupling tick
// A's command moves by at most one rate step (here 3 Nm per tick, which the drop from the hard
// coupling's torque saturates), as on every other tick of the stride.
TEST(EngineFaults, TheDecouplingTickKeepsTheTorqueRateBound) {
  struct InjectNaN final : TickProbe {
    void after_solve(int exo, control::WeccOutput& out) override {
      if (armed && exo == 1) out.motor_torque[1] = std::numeric_limits<double>::quiet_NaN();
    }
    bool armed = false;
  } probe;
  DyadConfig config = sim_config();
  constexpr double kRate = 1000.0;  // Nm/s: 3 Nm per 3 ms tick
  for (ExoConfig& x : config.exo) x.wecc.limits.torque_rate_max.setConstant(kRate);
  Rig rig(config, nullptr, &probe);
  start_coupled(rig);
  Engine& e = *rig.engine;
  const double step = kRate * e.config().period();
  const control::JointLimits& lim = e.config().exo[0].wecc.limits;
  // How far A's command may move in a tick: one rate step, or further only back into a torque
  // and power box that shrank (the knee's power bound does so in swing).
  const auto allowed = [&](double previous, double qd, int j) {
    const double box = std::min(lim.torque_max[j], lim.power_max[j] / std::abs(qd));
    return step + std::max(0.0, std::abs(previous) - box);
  };
  std::array<double, 4> before = e.snapshot().exo[0].motor_torque;
  double worst = 0, on_fault_tick = 0;  // moved / allowed
  for (int k = 0; k < 400; ++k) {       // 1.2 s: the fault lands mid-stride
    probe.armed = k == 200;
    e.run_ticks(1);
    const Snapshot s = e.snapshot();
    double ratio = 0, moved = 0;
    for (int j = 0; j < 4; ++j) {
      const double m = std::abs(s.exo[0].motor_torque[j] - before[j]);
      moved = std::max(moved, m);
      ratio = std::max(ratio, m / allowed(before[j], s.exo[0].qd[j + 1], j));
    }
    worst = std::max(worst, ratio);
    if (k == 200) {
      on_fault_tick = ratio;
      ASSERT_TRUE(s.exo[1].stopped);
      ASSERT_FALSE(s.exo[0].stopped);
      ASSERT_TRUE(all_zero(s.exo[0].tau_int_desired));
      EXPECT_GT(moved, 0.5 * step);  // the drop asks for more than the bound gives
    }
    before = s.exo[0].motor_torque;
  }
  EXPECT_EQ(e.snapshot().exo[0].faults, 0u);  // A renders on, without a fault of its own
  EXPECT_LE(on_fault_tick, 1 + 1e-9);
  EXPECT_LE(worst, 1 + 1e-9);
}

// Recovery is explicit: clear_faults goes back to transparency with torque off; enabling and a
// new coupling are accepted afterwards, and the coupling ramps in from zero.
TEST(EngineFaults, RecoveryIsExplicitAndStartsFromZero) {
  Rig rig(sim_config(), nullptr, nullptr);
  start_coupled(rig);
  Engine& e = *rig.engine;
  rig.dyad().nodes(1).lose_frames(10, e.config().exo[1].hw.drive_nodes[0]);
  e.run_ticks(20);
  ASSERT_EQ(e.snapshot().level, Reaction::kStopExo);
  ASSERT_TRUE(e.snapshot().exo[1].stopped);
  ASSERT_TRUE(e.clear_faults());
  e.run_ticks(1);
  Snapshot s = e.snapshot();
  EXPECT_EQ(s.level, Reaction::kNone);
  EXPECT_EQ(s.exo[0].torque, TorqueState::kEnabled);   // kept transparency throughout
  EXPECT_EQ(s.exo[1].torque, TorqueState::kDisabled);  // was stopped: torque off until enabled
  EXPECT_FALSE(s.coupling_active);
  ASSERT_TRUE(e.enable_torque());
  ASSERT_TRUE(e.set_coupling(joint_coupling(70, 10)));
  e.run_ticks(30);
  s = e.snapshot();
  EXPECT_TRUE(s.torque_enabled);
  EXPECT_TRUE(s.coupling_active);
  // Ramping in again from zero at 50 Nm/rad per s: well below 70 after a few ticks.
  EXPECT_GT(s.exo[0].coupling_k[0], 0.0);
  EXPECT_LT(s.exo[0].coupling_k[0], 10.0);
}

TEST(EngineFaults, AbortRampsTheCouplingDownThenStopsBoth) {
  Rig rig(sim_config());
  start_coupled(rig);
  Engine& e = *rig.engine;
  const double t0 = e.now();
  ASSERT_TRUE(e.abort_session());
  double stopped_at = -1;
  while (e.now() < t0 + 4) {
    e.run_ticks(1);
    const Snapshot s = e.snapshot();
    if (s.exo[0].torque == TorqueState::kStopped) {
      stopped_at = s.time;
      EXPECT_EQ(s.exo[1].torque, TorqueState::kStopped);
      EXPECT_EQ(s.exo[0].coupling_k[0], 0.0);
      break;
    }
    ASSERT_EQ(s.exo[0].torque, TorqueState::kEnabled);  // rendering while ramping down
  }
  // K ramps from 70 to 0 at 50 Nm/rad per s (coupling::RampRates): 1.4 s, then the stop.
  EXPECT_NEAR(stopped_at - t0, 70.0 / 50.0, 0.02);
  e.run_ticks(5);
  for (int i = 0; i < kExos; ++i) {
    EXPECT_EQ(rig.dyad().nodes(i).applied_torque(), model::Vec4::Zero());
    EXPECT_EQ(EngineTester::device(e, i).drive(0).state(), canopen::Cia402State::SwitchedOn);
  }
  EXPECT_EQ(e.snapshot().level, Reaction::kNone);  // an abort is no fault
}

TEST(EngineFaults, AFullCommandQueueIsReportedNotBlocking) {
  Rig rig(sim_config());
  rig.start();
  Engine& e = *rig.engine;
  for (std::size_t k = 0; k < CommandQueue::capacity(); ++k) ASSERT_TRUE(e.mark("m"));
  const CommandResult r = e.mark("one too many");
  EXPECT_EQ(r.status, CommandStatus::kQueueFull);
  EXPECT_THAT(r.reason, HasSubstr("command queue full"));
  const auto bad = e.set_coupling(joint_coupling(500, 10));  // beyond the 100 Nm/rad limit
  EXPECT_EQ(bad.status, CommandStatus::kRejected);
  EXPECT_FALSE(bad.reason.empty());
  EXPECT_TRUE(e.wait_idle(1));
  EXPECT_EQ(e.snapshot().commands_applied, CommandQueue::capacity() + 1);  // + enable_torque
  EXPECT_TRUE(e.mark("room again"));
}

// A log that cannot be written stops the session safely rather than running unlogged.
class FailingFileSystem final : public log::FileSystem {
 public:
  explicit FailingFileSystem(std::shared_ptr<log::FileSystem> real) : real_(std::move(real)) {}
  int create_directories(const std::filesystem::path& d) override {
    return real_->create_directories(d);
  }
  bool exists(const std::filesystem::path& p) override { return real_->exists(p); }
  int rename(const std::filesystem::path& a, const std::filesystem::path& b) override {
    return real_->rename(a, b);
  }
  int open_for_writing(const std::filesystem::path& f,
                       std::unique_ptr<log::OutputFile>& out) override {
    const int err = real_->open_for_writing(f, out);
    if (err == 0 && f.extension() == ".csv") out = std::make_unique<Full>(std::move(out), full);
    return err;
  }
  std::shared_ptr<std::atomic<bool>> full = std::make_shared<std::atomic<bool>>(false);

 private:
  struct Full final : log::OutputFile {
    Full(std::unique_ptr<log::OutputFile> f, std::shared_ptr<std::atomic<bool>> flag)
        : f_(std::move(f)), flag_(std::move(flag)) {}
    int write_all(std::string_view d) override { return *flag_ ? ENOSPC : f_->write_all(d); }
    int sync() override { return f_->sync(); }
    int close() override { return f_->close(); }
    std::unique_ptr<log::OutputFile> f_;
    std::shared_ptr<std::atomic<bool>> flag_;
  };
  std::shared_ptr<log::FileSystem> real_;
};

TEST(EngineFaults, AFailingLogStopsBothExos) {
  log::testing::TempFolder folder;
  auto fs = std::make_shared<FailingFileSystem>(log::posix_file_system());
  log::SessionConfig c;
  c.info.protocol_name = "full-disk";
  c.info.protocol_source = "--";
  c.out_dir = folder.path() / "s";
  c.sync_on_flush = false;
  c.flush_interval = std::chrono::milliseconds(20);
  c.fs = fs;
  auto writer = log::SessionWriter::create(c);
  Rig rig(sim_config(), writer.get());
  start_coupled(rig);
  Engine& e = *rig.engine;
  fs->full->store(true);
  for (int k = 0; k < 20000 && e.snapshot().level != Reaction::kStopBoth; ++k) {
    e.run_ticks(1);
    if (k % 50 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  const Snapshot s = e.snapshot();
  EXPECT_EQ(s.level, Reaction::kStopBoth);
  EXPECT_TRUE(s.log_failed);
  EXPECT_TRUE(s.exo[0].stopped && s.exo[1].stopped);
  EXPECT_EQ(s.faults, 1u << static_cast<int>(FaultKind::kLogFailure));
  e.run_ticks(5);
  for (int i = 0; i < kExos; ++i)
    EXPECT_EQ(rig.dyad().nodes(i).applied_torque(), model::Vec4::Zero());
  EXPECT_THAT(writer->failure_message(), HasSubstr("No space left on device"));
}

}  // namespace
}  // namespace exodyad::engine::testing
