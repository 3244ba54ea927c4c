add_executable(exodyad main.cpp cmd_bus.cpp cmd_report.cpp cmd_check.cpp cmd_run.cpp run_support.cpp
               session_watchdog.cpp
               cmd_repl.cpp)
target_include_directories(exodyad PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(exodyad PRIVATE exodyad_warnings)
target_link_libraries(exodyad PRIVATE exodyad::can)
target_link_libraries(exodyad PRIVATE exodyad::analysis)
target_link_libraries(exodyad PRIVATE exodyad::script)
target_link_libraries(exodyad PRIVATE exodyad::backends)
# exodyad sim (issue 7 part B): the simulated dyad on named buses.
target_sources(exodyad PRIVATE cmd_sim.cpp cmd_probe.cpp)
target_link_libraries(exodyad PRIVATE exodyad::sim)
