cmake_minimum_required(VERSION 3.25)
project(exodyad VERSION 0.1.0 LANGUAGES CXX C
        DESCRIPTION "Virtual physical coupling of two lower-limb exoskeletons")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(EXODYAD_WERROR "Treat compiler warnings as errors (on in scripts/setup and CI)" OFF)
option(EXODYAD_TESTS "Build the tests (and, by the three below, more)" ON)
option(EXODYAD_BENCHMARKS "Build the benchmarks (tests/bench)" ON)
option(EXODYAD_VCAN_TESTS "Build the vcan tests and their helper programs (tests/vcan)" ON)
option(EXODYAD_FUZZ_REPLAY "Build the fuzz targets as seed-corpus replays (tests/fuzz)" ON)
# scripts/test's sanitizer stages: "address,undefined" or "thread", for every target of the
# project (the third-party libraries stay as Debian built them).
set(EXODYAD_SANITIZE "" CACHE STRING "Sanitizers for -fsanitize= (empty: none)")

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
  set(CMAKE_C_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

# Every dependency is a Debian package, found through CMake configs or pkg-config.
find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)
pkg_check_modules(KDL REQUIRED IMPORTED_TARGET orocos-kdl)
pkg_check_modules(LUA REQUIRED IMPORTED_TARGET lua5.4)
pkg_check_modules(SOCKETCAN REQUIRED IMPORTED_TARGET libsocketcan)
pkg_check_modules(LIBEDIT REQUIRED IMPORTED_TARGET libedit)
# Debian's civetweb CMake config references /usr/bin/civetweb from another
# package; find the library and header directly instead.
find_library(CIVETWEB_LIBRARY civetweb REQUIRED)
find_path(CIVETWEB_INCLUDE_DIR civetweb.h REQUIRED)
add_library(civetweb::civetweb UNKNOWN IMPORTED)
set_target_properties(civetweb::civetweb PROPERTIES
  IMPORTED_LOCATION ${CIVETWEB_LIBRARY}
  INTERFACE_INCLUDE_DIRECTORIES ${CIVETWEB_INCLUDE_DIR})

# Project-wide warning set; third-party headers come in through imported
# targets and are therefore treated as system headers.
add_library(exodyad_warnings INTERFACE)
target_compile_options(exodyad_warnings INTERFACE -Wall -Wextra -Wpedantic
  $<$<BOOL:${EXODYAD_WERROR}>:-Werror>)

if(EXODYAD_SANITIZE)
  # Every report ends the process: UBSan does not recover, ASan and TSan stop at their first
  # report by the options scripts/test sets (halt_on_error).
  add_compile_options(-fsanitize=${EXODYAD_SANITIZE} -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${EXODYAD_SANITIZE})
endif()

include(GNUInstallDirs)
set(EXODYAD_DATADIR "${CMAKE_INSTALL_FULL_DATADIR}/exodyad")
configure_file(src/version.hpp.in ${CMAKE_BINARY_DIR}/generated/version.hpp @ONLY)

add_subdirectory(src)

if(EXODYAD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  find_package(benchmark REQUIRED)
  add_subdirectory(tests)
endif()

install(TARGETS exodyad RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# man/ is flat (exodyad.1, exodyad-protocol.5, ...); each page goes to its section.
file(GLOB EXODYAD_MAN_PAGES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/man/*.[1-9])
foreach(page IN LISTS EXODYAD_MAN_PAGES)
  string(REGEX MATCH "[1-9]$" section "${page}")
  install(FILES ${page} DESTINATION ${CMAKE_INSTALL_MANDIR}/man${section})
endforeach()
install(DIRECTORY hw/ DESTINATION ${CMAKE_INSTALL_DATADIR}/exodyad/hw)
install(DIRECTORY protocols/ DESTINATION ${CMAKE_INSTALL_DATADIR}/exodyad/protocols)
