#pragma once
// `exodyad calibrate`: the operator's calibration steps on the engine, torque off throughout,
// and the calibration file they write beside the description (hardware/calibration.hpp).
//
// The engine starts up as for a run (buses, every node configured, its serial number read from
// 0x1018:04) on the description as written, without a calibration it may already have, then
// holds in transparency, drives at Switched On, while each step is measured:
//   strain  exos unloaded and hanging: start-up's strain-gauge zeroing (averaged over
//           strain_zeroing_time), after the nodes' internal calibration when the description
//           says they have one; a gauge whose readings never changed is refused;
//   imu     backpack upright: the mean pitch over the window becomes the pitch offset;
//   home    the exo held in its home_posture: the mean joint angles over the window give each
//           drive's counts at anatomical zero.
// Each step is preceded by its prompt (answered by `yes`). The file keeps what it held for the
// other exo and steps; the steps of an exo whose serials changed are dropped.
#include <ctime>
#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "hardware/calibration.hpp"
#include "hardware/hardware.hpp"

namespace exodyad::script {

struct CalibrateOptions {
  std::vector<CalibrationStep> steps;  // in the order strain, imu, home
  int exo = -1;                        // 0 A, 1 B, -1 both
  bool yes = false;                    // every prompt answered yes
  std::ostream* out = nullptr;         // prompts and results; nullptr: std::cout
  int input_fd = 0;                    // the operator's answers
  double window = 2.0;                 // s over which the IMU and the encoders are averaged
  std::time_t now = 0;                 // the steps' date; 0: the wall clock's
  // The simulated dyad in real time, as real exos always run (default: on the stepped clock).
  bool real_time = false;
};

struct CalibrateOutcome {
  enum class Status : std::uint8_t {
    kWritten,   // the file holds the steps' results
    kRefused,   // a step's measurement is refused (a stuck gauge, no IMU reading)
    kDeclined,  // the operator did not answer yes
    kFailed,    // start-up or the buses failed, a fault during a step, the file not written
  };
  Status status = Status::kWritten;
  std::string message;  // what was refused or failed, or the file written
};

// description: the description's file (the calibration goes beside it). Blocking.
CalibrateOutcome calibrate(const HardwareDescription& hw, const std::filesystem::path& description,
                           const CalibrateOptions& options);

}  // namespace exodyad::script
