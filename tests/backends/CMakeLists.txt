# The bus backends: what they check of a configuration before an engine drives it, and the
# simulated backend's way to the simulator.
exodyad_add_test(test_backends SOURCES test_dyad_checks.cpp test_backends.cpp
  LIBS exodyad::backends)
