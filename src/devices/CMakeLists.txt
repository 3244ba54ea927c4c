# The X2 as seen over CANopen (by the engine and the simulated dyad's nodes): configuration,
# unit conversions shared with the simulated nodes, bus load, start-up and the tick path.
exodyad_add_layer(devices
  SOURCES x2_config.cpp x2_layout.cpp technaid_imu.cpp bus_frames.cpp x2_device.cpp
          x2_startup.cpp x2_drive_setup.cpp x2_drive_objects.cpp x2_probe.cpp x2_reading.cpp
  DEPS exodyad::canopen PRIVATE exodyad::model)
