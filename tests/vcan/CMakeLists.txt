# Tests with label vcan: run inside the QEMU guest by scripts/vcan-test, or on
# a lab PC whose kernel has vcan (README, "Tests against vcan"). Each test
# spans two or more processes: helper programs built here, the exodyad binary,
# or can-utils. Nothing here touches CAN at static-initialization time, so
# gtest_discover_tests (--gtest_list_tests on the build host, whose kernel may
# have no CAN) always succeeds.

add_library(exodyad_vcan_support STATIC child_process.cpp)
target_include_directories(exodyad_vcan_support PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(exodyad_vcan_support PUBLIC GTest::gtest PRIVATE exodyad_warnings)
target_compile_definitions(exodyad_vcan_support PRIVATE
  EXODYAD_BINARY_DIR="${PROJECT_BINARY_DIR}"
  EXODYAD_CLI_PATH="$<TARGET_FILE:exodyad>")
# Tests run the exodyad binary: building any vcan test builds it too.
add_dependencies(exodyad_vcan_support exodyad)

# The child-process support above is shared with the integration tests; the rest is the vcan
# stage's only.
if(NOT EXODYAD_VCAN_TESTS)
  return()
endif()

exodyad_add_test(test_vcan_environment
  SOURCES test_vcan_environment.cpp
  LIBS exodyad_vcan_support
  LABELS vcan)

# The other process of the SocketCanBus tests.
add_executable(vcan_bus_peer vcan_bus_peer.cpp)
target_include_directories(vcan_bus_peer PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(vcan_bus_peer PRIVATE exodyad::can exodyad_warnings)

exodyad_add_test(test_vcan_socketcan_bus
  SOURCES test_vcan_socketcan_bus.cpp
  LIBS exodyad::can exodyad_vcan_support
  LABELS vcan)
add_dependencies(test_vcan_socketcan_bus vcan_bus_peer)

exodyad_add_test(test_vcan_bus_cli
  SOURCES test_vcan_bus_cli.cpp
  LIBS exodyad_vcan_support
  LABELS vcan)

# The two processes of the CANopen tests: the master side and CiA 402 drive
# nodes of the slave side of src/canopen, each on its own SocketCanBus.
foreach(helper vcan_canopen_master vcan_canopen_slave)
  add_executable(${helper} ${helper}.cpp)
  target_include_directories(${helper} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(${helper} PRIVATE exodyad::canopen exodyad::can exodyad_warnings)
endforeach()

exodyad_add_test(test_vcan_canopen
  SOURCES test_vcan_canopen.cpp
  LIBS exodyad_vcan_support
  LABELS vcan)
add_dependencies(test_vcan_canopen vcan_canopen_master vcan_canopen_slave)

# SIGKILL of the engine: vcan_engine (the whole engine on SocketCAN, configured in C++
# like hw/vcan-dyad.lua) against `exodyad sim` in another process.
add_executable(vcan_engine vcan_engine.cpp)
target_link_libraries(vcan_engine PRIVATE exodyad::backends exodyad_warnings)
exodyad_add_test(test_vcan_faults
  SOURCES test_vcan_faults.cpp
  LIBS exodyad::devices exodyad_vcan_support
  LABELS vcan)
add_dependencies(test_vcan_faults vcan_engine)

# Commissioning (probe, the lab's drive set-up at 333 Hz, 0x6007): `exodyad sim` in its factory
# state against `exodyad probe` and `exodyad run` in other processes.
exodyad_add_test(test_vcan_commissioning
  SOURCES test_vcan_commissioning.cpp
  LIBS exodyad_vcan_support
  LABELS vcan)

# The start on real exos (the button test, the torque prompt, clear): `exodyad sim` with its
# stdin as the handles, `exodyad run` on a pseudo-terminal, this process listening on the buses.
exodyad_add_test(test_vcan_operator
  SOURCES test_vcan_operator.cpp
  LIBS exodyad::can exodyad_vcan_support
  LABELS vcan)
target_link_libraries(test_vcan_operator PRIVATE util)
