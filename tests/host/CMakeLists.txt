# The engine-backed host: protocols against the simulated dyad on the stepped clock and in real
# time, the session folder, prompts, the status line, interrupts.
exodyad_add_test(test_host SOURCES test_engine_host.cpp LIBS exodyad::host LABELS unit threads)
# exodyad calibrate's steps against the simulated dyad on the stepped clock, the calibration file
# and what run refuses.
exodyad_add_test(test_calibrator SOURCES test_calibrator.cpp LIBS exodyad::host LABELS unit threads)
# The start on real exos (button test, torque prompt, clear) on the simulated dyad, stepped.
exodyad_add_test(test_operator_start SOURCES test_operator_start.cpp LIBS exodyad::host)
