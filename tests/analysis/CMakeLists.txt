exodyad_add_test(test_analysis
  SOURCES test_metrics.cpp test_report.cpp
  LIBS exodyad::analysis)
# The CLI test runs the exodyad binary (path under EXODYAD_BINARY_DIR): build it first.
add_dependencies(test_analysis exodyad)
# The unidirectional trial with visual feedback through EngineHost (src/host) on the simulated
# dyad (stepped clock, two simulated minutes: about 10 s).
if(TARGET exodyad::host)
  exodyad_add_test(test_feedback_asymmetry SOURCES test_feedback_asymmetry.cpp
    LIBS exodyad::analysis exodyad::host
    LABELS integration threads)
endif()
