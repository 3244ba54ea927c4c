include(GoogleTest)

# exodyad_add_test(NAME SOURCES ... LIBS ... [LABELS ...] [RUN_SERIAL])
# One GoogleTest binary; every TEST becomes a CTest test with the labels given
# (default "unit"). The vcan label is run inside the QEMU guest by
# scripts/vcan-test, never on the host. RUN_SERIAL: ctest runs its tests with
# no other test beside them (a test that loads the machine enough to make the
# real-time tests miss their deadlines). The label threads marks a binary whose tests run
# threads of the project's own (the engine's loop, the session writer, the display server, the
# simulated dyad in real time, the REPL during a run): the target threaded_tests builds them, and
# scripts/test runs them under ThreadSanitizer.
function(exodyad_add_test name)
  cmake_parse_arguments(T "RUN_SERIAL" "" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT T_LABELS)
    set(T_LABELS unit)
  endif()
  set(T_SERIAL FALSE)
  if(T_RUN_SERIAL)
    set(T_SERIAL TRUE)
  endif()
  add_executable(${name} ${T_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gmock GTest::gtest_main
                        exodyad_warnings)
  target_compile_definitions(${name} PRIVATE
    EXODYAD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    EXODYAD_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} PROPERTIES LABELS "${T_LABELS}" RUN_SERIAL ${T_SERIAL}
                       DISCOVERY_TIMEOUT 60)
  # The discovery script splits a list of labels into words (CMake 3.25): a second label is set
  # by ctest after the discovered tests are known (the list of them is ${name}_TESTS).
  list(LENGTH T_LABELS n)
  if(n GREATER 1)
    set(labels_file ${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake)
    file(WRITE ${labels_file}
         "if(${name}_TESTS)\n"
         "  set_tests_properties(\${${name}_TESTS} PROPERTIES LABELS \"${T_LABELS}\")\n"
         "endif()\n")
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${labels_file})
  endif()
  if("threads" IN_LIST T_LABELS)
    set_property(GLOBAL APPEND PROPERTY EXODYAD_THREADED_TESTS ${name})
  endif()
endfunction()

# exodyad_add_benchmark(NAME SOURCES ... LIBS ...): Google Benchmark binary,
# never a test (a test never asserts a timing); scripts/bench runs them all.
function(exodyad_add_benchmark name)
  cmake_parse_arguments(B "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${B_SOURCES})
  target_link_libraries(${name} PRIVATE ${B_LIBS} benchmark::benchmark_main
                        exodyad_warnings)
  set_property(GLOBAL APPEND PROPERTY EXODYAD_BENCHMARKS ${name})
endfunction()

set(_dirs structure can canopen model control coupling sim devices log analysis engine backends
          display script hardware host repl cli integration vcan man)
if(EXODYAD_BENCHMARKS)
  list(APPEND _dirs bench)
endif()
if(EXODYAD_FUZZ_REPLAY)
  list(APPEND _dirs fuzz)
endif()
foreach(dir IN LISTS _dirs)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

get_property(_threaded GLOBAL PROPERTY EXODYAD_THREADED_TESTS)
add_custom_target(threaded_tests DEPENDS ${_threaded})

get_property(_benches GLOBAL PROPERTY EXODYAD_BENCHMARKS)
if(_benches)
  add_custom_target(benchmarks DEPENDS ${_benches})
endif()
