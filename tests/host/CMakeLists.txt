# The engine-backed host: protocols against the simulated dyad on the stepped clock and in real
# time, the session folder, prompts, the status line, interrupts.
exodyad_add_test(test_host SOURCES test_engine_host.cpp LIBS exodyad::host LABELS unit threads)
