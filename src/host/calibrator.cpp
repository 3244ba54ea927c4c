#include "host/calibrator.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

#include "engine/engine.hpp"
#include "host/engine_host.hpp"
#include "host/operator_terminal.hpp"
#include "model/names.hpp"

namespace exodyad::script {

namespace {

using Status = CalibrateOutcome::Status;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

// The nodes' internal calibration leaves their values standing still for about 1.2-1.5 s (CORC).
constexpr std::chrono::milliseconds kStrainNodeSettle{1600};
// The estimator's pitch settles within this after start-up or a new posture.
constexpr double kSettle = 0.5;

bool has(const CalibrateOptions& o, CalibrationStep step) {
  return std::find(o.steps.begin(), o.steps.end(), step) != o.steps.end();
}

bool selected(const CalibrateOptions& o, int exo) { return o.exo < 0 || o.exo == exo; }

std::string exo_name(int i) { return i ? "B" : "A"; }

std::string seconds(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%g s", s);
  return b;
}

// The dyad to measure with: as the description writes it, no serials expected, the gauges
// zeroed at start-up only when the strain step is to be made.
HardwareDescription measuring(const HardwareDescription& hw, bool strain) {
  HardwareDescription m = hw;
  m.dyad = described_dyad(hw);
  m.as_described.reset();
  m.calibration.reset();
  for (engine::ExoConfig& e : m.dyad.exo) {
    e.hw.calibrated_serials.clear();
    e.hw.strain_zeroing_at_start_up = strain;
  }
  // The simulated users hold still through every step, as the operator's prompts ask.
  for (sim::SimulatedExoConfig& p : m.simulator.plant) p.walking = false;
  return m;
}

struct Means {
  std::array<std::array<double, 5>, engine::kExos> q{};
  std::uint64_t samples = 0;
  std::uint32_t faults = 0;
};

// The mean of every exo's q over `seconds` of engine time after kSettle: each tick once
// (stepped), or each snapshot the loop published (real time).
Means mean_posture(engine::Engine& e, double seconds) {
  Means m;
  const double from = e.now() + kSettle, to = from + seconds;
  std::uint64_t seen = 0;
  for (;;) {
    if (e.stepped()) {
      e.run_ticks(1);
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      if (!e.running()) break;
    }
    const engine::Snapshot s = e.snapshot();
    if (s.version == seen) continue;
    seen = s.version;
    m.faults |= s.faults;
    if (s.time > to || m.faults != 0) break;
    if (s.time < from || s.exo[0].state_held || s.exo[1].state_held) continue;
    for (int i = 0; i < engine::kExos; ++i)
      for (int k = 0; k < 5; ++k) m.q[i][k] += s.exo[i].q[k];
    ++m.samples;
  }
  for (auto& q : m.q)
    for (double& v : q) v /= std::max<std::uint64_t>(m.samples, 1);
  return m;
}

class Session {
 public:
  Session(const HardwareDescription& hw, const CalibrateOptions& o)
      : hw_(hw),
        o_(o),
        out_(o.out ? *o.out : std::cout),
        terminal_(out_, o.input_fd, StatusMode::kNone, 1.0) {}

  CalibrateOutcome run(const std::filesystem::path& description);

 private:
  bool confirm(const std::string& what) {
    out_ << what << '\n';
    if (o_.yes) {
      out_ << "(--yes)\n";
      return true;
    }
    const std::optional<std::string> a = terminal_.ask("ready? [y/N] ", [] { return true; });
    return a && (*a == "y" || *a == "yes");
  }
  CalibrateOutcome strain(Calibration& c);
  CalibrateOutcome imu(Calibration& c);
  CalibrateOutcome home(Calibration& c);
  std::optional<CalibrateOutcome> sample(Means& m);

  const HardwareDescription& hw_;
  const CalibrateOptions& o_;
  std::ostream& out_;
  OperatorTerminal terminal_;
  HardwareDescription m_;
  std::unique_ptr<engine::Engine> engine_;
  std::time_t now_ = 0;
};

CalibrateOutcome declined(const char* step) {
  return {Status::kDeclined, std::string(step) + ": not answered yes; nothing calibrated"};
}

std::optional<CalibrateOutcome> Session::sample(Means& m) {
  m = mean_posture(*engine_, o_.window);
  if (m.faults != 0)
    return CalibrateOutcome{Status::kFailed,
                            "a fault during the measurement: " + fault_names(m.faults)};
  if (m.samples == 0)
    return CalibrateOutcome{Status::kRefused, "no complete reading of both exos during the " +
                                                  seconds(o_.window) + " window (PDOs missing)"};
  return std::nullopt;
}

CalibrateOutcome Session::strain(Calibration& c) {
  std::ostringstream os;
  for (int i = 0; i < engine::kExos; ++i) {
    if (!selected(o_, i)) continue;
    const devices::X2Device& d = *engine_->device(i);
    if (const std::uint8_t stuck = d.zeroing_constant_mask(); stuck != 0) {
      std::string joints;
      for (int j = 0; j < devices::kJoints; ++j)
        if (stuck >> j & 1u)
          joints += std::string(joints.empty() ? "" : ", ") + model::joint_text(j);
      return {Status::kRefused,
              "strain: exo " + exo_name(i) + " " + joints + " strain gauge read the same value " +
                  "throughout the " + seconds(m_.dyad.exo[i].hw.strain_zeroing_time) +
                  " window (stuck: check the gauge, its amplifier and cable); nothing written"};
    }
    std::array<double, devices::kJoints> offsets{};
    std::copy(d.strain_offsets().begin(), d.strain_offsets().end(), offsets.begin());
    c.exo[i].strain_offset_raw = offsets;
    c.exo[i].made[0] = now_;
    os << "strain: exo " << exo_name(i) << " offsets [raw]";
    for (double v : offsets) os << ' ' << v;
    os << '\n';
  }
  out_ << os.str();
  return {};
}

CalibrateOutcome Session::imu(Calibration& c) {
  if (!confirm("imu: the backpack upright (exodyad's pitch 0; CORC's IMU angle 90 deg), held "
               "still for " +
               seconds(o_.window)))
    return declined("imu");
  Means m;
  if (auto bad = sample(m)) return *bad;
  for (int i = 0; i < engine::kExos; ++i) {
    if (!selected(o_, i) || !m_.dyad.exo[i].hw.imu.present) continue;
    const double offset = m_.dyad.exo[i].estimator.imu.pitch_offset + m.q[i][0];
    c.exo[i].pitch_offset = offset;
    c.exo[i].made[1] = now_;
    out_ << "imu: exo " << exo_name(i) << " pitch offset " << offset / kDeg << " deg\n";
  }
  return {};
}

CalibrateOutcome Session::home(Calibration& c) {
  std::ostringstream want;
  for (int i = 0; i < engine::kExos; ++i) {
    if (!selected(o_, i)) continue;
    want << "\n  exo " << exo_name(i) << ":";
    for (int j = 0; j < devices::kJoints; ++j)
      want << ' ' << model::joint_text(j) << ' ' << m_.dyad.exo[i].hw.home_posture[j] / kDeg;
    want << " deg";
  }
  if (!confirm("home: hold the exo in its home_posture, still, for " + seconds(o_.window) + ":" +
               want.str()))
    return declined("home");
  Means m;
  if (auto bad = sample(m)) return *bad;
  for (int i = 0; i < engine::kExos; ++i) {
    if (!selected(o_, i)) continue;
    const devices::X2Config& x = m_.dyad.exo[i].hw;
    std::array<std::int32_t, devices::kJoints> counts{};
    out_ << "home: exo " << exo_name(i) << " offset_counts";
    for (int j = 0; j < devices::kJoints; ++j) {
      const devices::DriveMapping& d = x.drives[j];
      const double off =
          d.offset_counts + d.sign * (m.q[i][j + 1] - x.home_posture[j]) * d.counts_per_rad();
      counts[j] = static_cast<std::int32_t>(std::lround(off));
      out_ << ' ' << counts[j];
    }
    out_ << '\n';
    c.exo[i].offset_counts = counts;
    c.exo[i].made[2] = now_;
  }
  return {};
}

CalibrateOutcome Session::run(const std::filesystem::path& description) {
  now_ = o_.now ? o_.now : std::time(nullptr);
  const bool strain_step = has(o_, CalibrationStep::Strain);
  m_ = measuring(hw_, strain_step);
  if (strain_step && !confirm("strain: every exo unloaded and hanging, nobody in it, touching "
                              "nothing; torque stays off"))
    return declined("strain");

  engine::EngineOptions eo;
  eo.clock =
      hw_.simulated && !o_.real_time ? engine::ClockKind::kStepped : engine::ClockKind::kRealTime;
  eo.out = &out_;
  if (strain_step) eo.strain_node_settle = kStrainNodeSettle;
  std::vector<std::unique_ptr<log::LockFile>> locks;
  try {
    locks = lock_buses(m_);
    engine_ = engine::Engine::create(m_.dyad, make_backend(m_), std::move(eo));
  } catch (const std::exception& e) {
    return {Status::kFailed, e.what()};
  }
  if (const devices::StartupResult r = engine_->start_up(); !r)
    return {Status::kFailed, "start-up: " + r.message};

  Calibration c = hw_.calibration ? *hw_.calibration : Calibration{};
  c.description = description.filename().string();
  for (int i = 0; i < engine::kExos; ++i) {
    if (!selected(o_, i)) continue;
    const std::vector<devices::NodeSerial>& now = engine_->device(i)->serials();
    if (!c.exo[i].serials.empty() && c.exo[i].serials != now &&
        (c.exo[i].strain_offset_raw || c.exo[i].pitch_offset || c.exo[i].offset_counts))
      out_ << "exo " << exo_name(i) << ": other devices than those of " << c.file
           << " (serials differ): its earlier steps are dropped\n";
    if (c.exo[i].serials != now) c.exo[i] = ExoCalibration{};
    c.exo[i].serials = now;
  }
  using Step = CalibrateOutcome (Session::*)(Calibration&);
  const std::pair<CalibrationStep, Step> steps[] = {{CalibrationStep::Strain, &Session::strain},
                                                    {CalibrationStep::Imu, &Session::imu},
                                                    {CalibrationStep::Home, &Session::home}};
  for (const auto& [step, measure] : steps) {
    if (!has(o_, step)) continue;
    if (CalibrateOutcome r = (this->*measure)(c); !r.message.empty()) {
      engine_->stop();
      return r;
    }
  }
  engine_->stop();
  const std::filesystem::path file = calibration_path(description);
  c.file = Sandbox::display_name(file);
  try {
    write_calibration(c, m_.dyad, file);
  } catch (const std::exception& e) {
    return {Status::kFailed, e.what()};
  }
  return {Status::kWritten, "calibration written to " + c.file};
}

}  // namespace

CalibrateOutcome calibrate(const HardwareDescription& hw, const std::filesystem::path& description,
                           const CalibrateOptions& options) {
  Session s(hw, options);
  return s.run(description);
}

}  // namespace exodyad::script
