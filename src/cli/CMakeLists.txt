add_executable(exodyad main.cpp cmd_bus.cpp cmd_report.cpp cmd_check.cpp cmd_run.cpp run_support.cpp
               session_watchdog.cpp
               cmd_repl.cpp)
target_include_directories(exodyad PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(exodyad PRIVATE exodyad_warnings)
# The subcommands and the layers each one drives: run, check and repl the Lua layers on the
# engine (script, hardware, host, repl) and its backends, report the analysis, bus the CAN layer.
target_link_libraries(exodyad PRIVATE exodyad::can exodyad::analysis exodyad::script
                      exodyad::hardware exodyad::host exodyad::repl exodyad::backends)
# exodyad sim and probe: the simulated dyad's CANopen nodes on named buses, an X2 probed on one.
target_sources(exodyad PRIVATE cmd_sim.cpp cmd_probe.cpp cmd_calibrate.cpp)
target_link_libraries(exodyad PRIVATE exodyad::sim exodyad::devices)
