#pragma once
// The lab's description for two simulated X2s on vcan0 and vcan1 (`exodyad sim` in another
// process): what the vcan tests of commissioning and of the operator's start run `exodyad run`
// on, as real exos.
#include <filesystem>
#include <string>

#include "vcan/child_process.hpp"

namespace exodyad::vcan_test {

// A description of the two simulated X2s on vcan0 and vcan1 with the lab's drive set-up
// (profile torque, the factory PDO mapping kept) at 333 Hz. The IMUs are left out: the guest
// has one channel per exo, and the factory layout plus an IMU on it would need more than the
// channel (bus load at 333 Hz). The widened tolerances are the emulated guest's, named as a
// description names them.
inline std::string lab_on_vcan(const std::string& drive_setup, int rate_hz = 333) {
  const auto exo = [&](const char* interface) {
    return std::string("{ can_interface = \"") + interface +
           "\", imu = { present = false, separate_channel = false },\n"
           "    drive_setup = " +
           drive_setup +
           ",\n"
           "    startup = { switch_on_timeout_ms = 5000, transition_timeout_ms = 1000 },\n"
           "    max_missing_cycles = 200,\n"
           "    heartbeat = { drive_consumer_ms = 1000, master_consumer_ms = 1000 } }";
  };
  std::string overrides;
  for (const char* e : {"A", "B"})
    for (const char* key : {"imu.present", "heartbeat.drive_consumer_ms",
                            "heartbeat.master_consumer_ms", "max_missing_cycles"})
      overrides += std::string("    [\"") + e + "." + key +
                   "\"] = \"vcan guest: no IMU channel, an emulator that stalls\",\n";
  return "return {\n"
         "  name = \"vcan-lab\",\n"
         "  description = \"two simulated X2s on vcan0 and vcan1, the lab's drive set-up\",\n"
         "  simulated = false,\n"
         "  urdf = \"" EXODYAD_SOURCE_DIR
         "/hw/x2.urdf\",\n"
         "  feedback_reference = \"" EXODYAD_SOURCE_DIR
         "/hw/reference/normative-ankle.csv\",\n"
         "  rate_hz = " +
         std::to_string(rate_hz) +
         ",\n"
         "  bus_load_ceiling = 99,\n"
         "  supervisor = { max_overruns = 31 },\n"
         "  realtime = { priority = 80, lock_memory = false },\n"
         "  A = " +
         exo("vcan0") + ",\n  B = " + exo("vcan1") +
         ",\n"
         "  overrides = {\n" +
         overrides + "  },\n}\n";
}

// `exodyad calibrate --yes all` of the description at `hw` against `exodyad sim` (torque off; the
// simulated users stand until it is on), as a lab calibrates before its first run on real exos,
// which refuse to run without. Writes the calibration file beside `hw`.
inline ExitInfo calibrate_on_vcan(const std::filesystem::path& hw, std::string& output) {
  return run_command(
      {exodyad_binary(), "calibrate", "--hw", hw.string(), "--yes", "--window", "0.5", "all"},
      &output, ChildProcess::Stderr::ToStdout, 240s);
}

}  // namespace exodyad::vcan_test
