# The whole engine against the simulated dyad over the in-process buses, stepped clock.
exodyad_add_test(test_engine_integration
  SOURCES test_engine_startup.cpp test_engine_coupling.cpp test_engine_faults.cpp test_engine_determinism.cpp
          test_engine_trials.cpp
          test_engine_realtime.cpp test_loop_timing.cpp
  LIBS exodyad::backends
  LABELS integration threads)
# Fault injection (exodyad-safety(7)): every fault against the simulated dyad, stepped clock.
exodyad_add_test(test_faults
  SOURCES test_faults.cpp
  LIBS exodyad::backends
  LABELS integration threads)
# SIGTERM of the engine process: the engine in a child process (test_faults_child) against the
# in-process simulated dyad; the test signals it and reads the session folder it left.
add_executable(test_faults_child test_faults_child.cpp)
target_link_libraries(test_faults_child PRIVATE exodyad::backends exodyad_warnings)
exodyad_add_test(test_faults_signals
  SOURCES test_faults_signals.cpp
  LIBS exodyad::backends exodyad_vcan_support
  LABELS integration threads)
add_dependencies(test_faults_signals test_faults_child)
