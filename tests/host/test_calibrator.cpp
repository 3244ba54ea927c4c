// exodyad calibrate's steps against the simulated dyad on the stepped clock, driven as the real
// exos are (start-up, serials, zeroing, the engine's estimate): the calibration file they write
// recovers the simulator's true offsets (simulator.X.sensors.strain_offset, encoder_offset,
// imu_pitch_offset); a stuck gauge is refused; run refuses a calibration of other devices, a
// missing step and an old one; load_hardware applies what the file holds.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

#include "engine/engine.hpp"
#include "hardware/calibration.hpp"
#include "hardware/hardware.hpp"
#include "host/calibrator.hpp"
#include "script/errors.hpp"
#include "script/script_test_support.hpp"

namespace {

namespace fs = std::filesystem;
using exodyad::script::CalibrateOptions;
using exodyad::script::CalibrateOutcome;
using exodyad::script::Calibration;
using exodyad::script::CalibrationStep;
using exodyad::script::HardwareDescription;

constexpr double kDeg = std::numbers::pi / 180.0;

// The simulated user A stands in his exo in this posture (the walker's standing posture: knees
// 0.05 rad), which the description names as the home posture.
constexpr const char* kHome = "home_posture = { left_knee = 2.8648, right_knee = 2.8648 }";

// The truth of exo A's devices: gauge offset errors (Nm), encoder offsets (counts), IMU pitch
// offset (rad), serial numbers 1000 + node id.
constexpr double kStrainError[4] = {3, -2, 1.5, -4};
constexpr double kEncoder[4] = {5000, -3000, 200, 7000};
constexpr double kPitch = 0.05;

std::string description(const std::string& sensors_extra, const std::string& plant_extra = "",
                        int serial_base = 1000) {
  std::ostringstream s;
  s << "return {\n  simulated = true,\n  A = { " << kHome << " },\n  B = { " << kHome
    << " },\n  simulator = {\n    A = { serial_base = " << serial_base << ", " << plant_extra
    << " sensors = { strain_offset_spread = 0, imu_pitch_offset = " << kPitch
    << ",\n      strain_offset = { left_hip = 3, left_knee = -2, right_hip = 1.5, right_knee = -4 "
       "},\n      encoder_offset = { left_hip = 5000, left_knee = -3000, right_hip = 200, "
       "right_knee = 7000 }, "
    << sensors_extra << " } },\n  },\n}\n";
  return s.str();
}

class Calibrate : public ::testing::Test {
 protected:
  void SetUp() override { exodyad::script::test::enter_source_dir(); }

  fs::path write(const std::string& name, const std::string& text) {
    const fs::path p = dir_.path() / name;
    std::ofstream(p) << text;
    return p;
  }
  // An hw/x2.urdf beside the file is not needed: the installed one is found.
  CalibrateOutcome calibrate(const fs::path& file, std::vector<CalibrationStep> steps,
                             std::time_t now = 1'800'000'000) {
    const HardwareDescription hw = exodyad::script::load_hardware(file);
    CalibrateOptions o;
    o.steps = std::move(steps);
    o.yes = true;
    o.out = &out_;
    o.now = now;
    return exodyad::script::calibrate(hw, file, o);
  }
  Calibration read(const fs::path& file) {
    const HardwareDescription hw = exodyad::script::load_hardware(file);
    EXPECT_TRUE(hw.calibration) << "no calibration beside " << file;
    return hw.calibration ? *hw.calibration : Calibration{};
  }

  exodyad::script::test::TempDir dir_;
  std::ostringstream out_;
};

constexpr const char* kZeros = "{ left_hip = 0, left_knee = 0, right_hip = 0, right_knee = 0 }";

// The gauges' offsets: raw = torque / scale + offset (CORC), the simulator's reading is the
// torque plus its error, so the true raw offset is 1500 + error / scale. A frictionless plant:
// with friction the standing user's gauges carry about 1 Nm of real torque at rest.
TEST_F(Calibrate, StrainRecoversTheGaugesTrueOffsetsWithin0_15Nm) {
  const fs::path hw =
      write("lab.lua", description("", "friction = { coulomb = " + std::string(kZeros) +
                                           ", viscous = " + kZeros + " },"));
  const CalibrateOutcome r = calibrate(hw, {CalibrationStep::Strain});
  ASSERT_EQ(r.status, CalibrateOutcome::Status::kWritten) << r.message << out_.str();
  const Calibration c = read(hw);
  const auto scales = exodyad::devices::X2Config{}.strain;
  ASSERT_TRUE(c.exo[0].strain_offset_raw);
  for (int j = 0; j < 4; ++j) {
    const double truth = 1500 + kStrainError[j] / scales[j].scale;
    EXPECT_NEAR((*c.exo[0].strain_offset_raw)[j], truth, 0.15 / std::abs(scales[j].scale))
        << "joint " << j;
  }
  EXPECT_FALSE(c.exo[0].pitch_offset);
  EXPECT_EQ(c.exo[0].made[0], 1'800'000'000);
}

// The encoders' counts at anatomical zero and the IMU's pitch when upright, with the simulated
// user standing (his posture within about 1 deg of the home posture, his trunk within 0.5 deg of
// upright).
TEST_F(Calibrate, ImuAndHomeRecoverThePitchAndEncoderOffsets) {
  const fs::path hw = write("lab.lua", description(""));
  const CalibrateOutcome r = calibrate(hw, {CalibrationStep::Imu, CalibrationStep::Home});
  ASSERT_EQ(r.status, CalibrateOutcome::Status::kWritten) << r.message << out_.str();
  const Calibration c = read(hw);
  ASSERT_TRUE(c.exo[0].pitch_offset);
  EXPECT_NEAR(*c.exo[0].pitch_offset, kPitch, 0.5 * kDeg);
  ASSERT_TRUE(c.exo[0].offset_counts);
  const double counts_per_deg = exodyad::devices::DriveMapping{}.counts_per_rad() * kDeg;
  for (int j = 0; j < 4; ++j)
    EXPECT_NEAR((*c.exo[0].offset_counts)[j], kEncoder[j], 1.0 * counts_per_deg) << "joint " << j;
  // Exo B's devices have no offsets beyond the description's.
  ASSERT_TRUE(c.exo[1].offset_counts);
  for (int j = 0; j < 4; ++j)
    EXPECT_NEAR((*c.exo[1].offset_counts)[j], 0, 1.0 * counts_per_deg) << "joint " << j;
  EXPECT_FALSE(c.exo[0].strain_offset_raw);
}

// The engine's loop thread ticks on its own while the steps sample its snapshots, as with
// real exos.
TEST_F(Calibrate, InRealTimeImuAndHomeRecoverTheOffsetsToo) {
  const fs::path file = write("lab.lua", description(""));
  const HardwareDescription hw = exodyad::script::load_hardware(file);
  CalibrateOptions o;
  o.steps = {CalibrationStep::Imu, CalibrationStep::Home};
  o.yes = true;
  o.out = &out_;
  o.window = 1.0;
  o.real_time = true;
  const CalibrateOutcome r = exodyad::script::calibrate(hw, file, o);
  ASSERT_EQ(r.status, CalibrateOutcome::Status::kWritten) << r.message << out_.str();
  const Calibration c = read(file);
  ASSERT_TRUE(c.exo[0].pitch_offset && c.exo[0].offset_counts);
  EXPECT_NEAR(*c.exo[0].pitch_offset, kPitch, 0.5 * kDeg);
  const double counts_per_deg = exodyad::devices::DriveMapping{}.counts_per_rad() * kDeg;
  for (int j = 0; j < 4; ++j)
    EXPECT_NEAR((*c.exo[0].offset_counts)[j], kEncoder[j], 1.0 * counts_per_deg) << "joint " << j;
}

TEST_F(Calibrate, TheFileHoldsTheSerialsAndLoadHardwareAppliesIt) {
  const fs::path hw = write("lab.lua", description(""));
  ASSERT_EQ(
      calibrate(hw, {CalibrationStep::Strain, CalibrationStep::Imu, CalibrationStep::Home}).status,
      CalibrateOutcome::Status::kWritten)
      << out_.str();
  const HardwareDescription d = exodyad::script::load_hardware(hw);
  ASSERT_TRUE(d.calibration);
  const auto& serials = d.calibration->exo[0].serials;
  ASSERT_EQ(serials.size(), 11u);  // 4 drives, 4 gauges, 2 feet, the handle
  for (const auto& s : serials) EXPECT_EQ(s.serial, 1000u + s.node) << "node " << int{s.node};
  const auto& e = d.dyad.exo[0];
  const auto& x = d.calibration->exo[0];
  EXPECT_FALSE(e.hw.strain_zeroing_at_start_up);
  EXPECT_EQ(e.hw.strain[1].offset_raw, (*x.strain_offset_raw)[1]);
  EXPECT_EQ(e.hw.drives[3].offset_counts, (*x.offset_counts)[3]);
  EXPECT_EQ(e.estimator.imu.pitch_offset, *x.pitch_offset);
  EXPECT_EQ(e.hw.calibrated_serials, serials);
  // What the simulated devices are stays the description's.
  ASSERT_TRUE(d.as_described);
  EXPECT_TRUE(d.as_described->exo[0].hw.strain_zeroing_at_start_up);
  EXPECT_EQ(d.as_described->exo[0].hw.drives[3].offset_counts, 0);
  EXPECT_EQ(exodyad::script::calibration_refusal(d, 1'800'000'000 + 3600), "");
  // Start-up keeps the calibration's strain offsets instead of zeroing the gauges.
  std::ostringstream startup;
  exodyad::engine::EngineOptions o;
  o.out = &startup;
  auto engine =
      exodyad::engine::Engine::create(d.dyad, exodyad::script::make_backend(d), std::move(o));
  ASSERT_TRUE(engine->start_up().ok) << startup.str();
  EXPECT_NE(startup.str().find("strain gauges of exo A: not zeroed, offsets [raw] of the "
                               "calibration "),
            std::string::npos)
      << startup.str();
  EXPECT_EQ(startup.str().find("strain gauges zeroed"), std::string::npos) << startup.str();
  EXPECT_EQ(engine->device(0)->strain_offsets()[1], (*x.strain_offset_raw)[1]);
  // check's simulated run of the description expects no serials of the simulated devices.
  const HardwareDescription s = exodyad::script::simulated_variant(d);
  EXPECT_TRUE(s.dyad.exo[0].hw.calibrated_serials.empty());
}

// The nodes' internal calibration (an SDO upload of 0x7050:FF) where the description says they
// have one; the simulated gauges do not, and answer with an abort.
TEST_F(Calibrate, TheNodesInternalCalibrationIsIssuedOnlyWhereTheDescriptionSaysSo) {
  std::string text = description("");
  text.replace(text.find("A = { home_posture"), 5, "A = { strain_internal_calibration = true, ");
  const fs::path hw = write("lab.lua", text);
  const CalibrateOutcome r = calibrate(hw, {CalibrationStep::Strain});
  EXPECT_EQ(r.status, CalibrateOutcome::Status::kFailed);
  EXPECT_NE(r.message.find("X2 'A': internal calibration of node 17 (strain gauge, left hip) "
                           "(SDO upload of 0x7050:FF): "),
            std::string::npos)
      << r.message;
  EXPECT_NE(r.message.find("set strain_internal_calibration = false"), std::string::npos);
}

TEST_F(Calibrate, AStuckGaugeIsRefusedAndNothingIsWritten) {
  const fs::path hw =
      write("lab.lua", description("strain_stuck = { left_hip = 0, left_knee = 1, right_hip = 0, "
                                   "right_knee = 0 }"));
  const CalibrateOutcome r = calibrate(hw, {CalibrationStep::Strain});
  EXPECT_EQ(r.status, CalibrateOutcome::Status::kRefused);
  EXPECT_NE(r.message.find("exo A left knee strain gauge read the same value throughout the 2 s "
                           "window (stuck"),
            std::string::npos)
      << r.message;
  EXPECT_FALSE(fs::exists(exodyad::script::calibration_path(hw)));
}

// Start-up of run (and check) on devices with other serial numbers than the calibration's.
TEST_F(Calibrate, StartUpRefusesACalibrationOfOtherDevices) {
  const fs::path hw = write("lab.lua", description(""));
  ASSERT_EQ(calibrate(hw, {CalibrationStep::Imu}).status, CalibrateOutcome::Status::kWritten);
  write("lab.lua", description("", "", 2000));  // other devices, the same calibration file
  const HardwareDescription d = exodyad::script::load_hardware(hw);
  exodyad::engine::EngineOptions o;
  o.out = &out_;
  auto engine =
      exodyad::engine::Engine::create(d.dyad, exodyad::script::make_backend(d), std::move(o));
  const exodyad::devices::StartupResult r = engine->start_up();
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("X2 'A': node 1 (drive, left hip) has serial 0x000007D1, the "
                           "calibration " +
                           (dir_.path() / "lab.calibration.lua").string() +
                           " was made with 0x000003E9: a "
                           "calibration of other devices"),
            std::string::npos)
      << r.message;
}

TEST_F(Calibrate, RunRefusesAMissingOrOldStepNamingIt) {
  const fs::path hw = write("lab.lua", description(""));
  HardwareDescription none = exodyad::script::load_hardware(hw);
  EXPECT_NE(exodyad::script::calibration_refusal(none, 0).find("run exodyad calibrate --hw "),
            std::string::npos);
  const std::time_t made = 1'800'000'000;
  ASSERT_EQ(calibrate(hw, {CalibrationStep::Imu, CalibrationStep::Home}, made).status,
            CalibrateOutcome::Status::kWritten);
  const HardwareDescription d = exodyad::script::load_hardware(hw);
  EXPECT_NE(exodyad::script::calibration_refusal(d, made).find(
                "holds no strain calibration of exo A: run exodyad calibrate --hw "),
            std::string::npos)
      << exodyad::script::calibration_refusal(d, made);
  ASSERT_EQ(calibrate(hw, {CalibrationStep::Strain}, made + 3600).status,
            CalibrateOutcome::Status::kWritten);
  const HardwareDescription all = exodyad::script::load_hardware(hw);
  EXPECT_EQ(exodyad::script::calibration_refusal(all, made + 24 * 3600), "");
  const std::string old = exodyad::script::calibration_refusal(all, made + 25 * 3600);
  EXPECT_NE(old.find("exo A's imu calibration of 2027-01-15T08:00:00Z is 25 h old, older than "
                     "calibration_max_age (24 h): redo it with exodyad calibrate --hw "),
            std::string::npos)
      << old;
  EXPECT_NE(old.find(" --exo A imu"), std::string::npos) << old;
}

TEST_F(Calibrate, AFileThatDoesNotReadNamesItsLineAndKey) {
  const fs::path hw = write("lab.lua", description(""));
  write("lab.calibration.lua",
        "return {\n  A = {\n    serials = { drives = { left_hip = 1 } },\n"
        "    imu = { date = \"yesterday\", pitch_offset = 1 },\n  },\n}\n");
  try {
    exodyad::script::load_hardware(hw);
    FAIL() << "no error";
  } catch (const exodyad::script::ScriptError& e) {
    EXPECT_NE(std::string(e.what()).find("lab.calibration.lua:4: A.imu.date: expected a UTC time"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
