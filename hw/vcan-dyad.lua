-- Two exos on Linux virtual CAN (docs/testing-vcan.md): `exodyad sim --bus-a vcan0 --bus-b vcan1`
-- plays the X2 nodes of both users in another process, and the engine drives them over the kernel's
-- vcan0 and vcan1 as it would two real X2s. Each backpack IMU shares its exo's channel (a vcan
-- stage has no second pair of interfaces). Everything else keeps the engine's defaults, which
-- are the X2's (CORC's configuration), which the simulator's nodes meet from their factory state.
return {
  name = "vcan-dyad",
  description = "two exos on vcan0 and vcan1 (exodyad sim in another process), IMUs on the same channels",
  simulated = false,
  A = {
    can_interface = "vcan0",
    imu = { separate_channel = false },  -- ids 0x01 (poll 0x3F) and 0x11 below SYNC's 0x080
  },
  B = {
    can_interface = "vcan1",
    imu = { separate_channel = false },
  },
  -- With each IMU on its exo's channel a 1 Mbit/s bus would carry 95 % at 333 Hz, above the
  -- default 80 % ceiling. A vcan has no bit time (frames are not serialized), so the ceiling
  -- protects nothing here; it is raised rather than running the controller at an untuned rate.
  -- Never copy this into a description of real buses (hw/lab-dyad.lua keeps 80 %).
  bus_load_ceiling = 99,
  -- A vcan guest rarely grants SCHED_FIFO; the engine says so at start-up and runs anyway.
  realtime = { priority = 80, lock_memory = false },
}
