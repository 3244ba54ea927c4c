find_package(nlohmann_json 3 REQUIRED)  # Debian: nlohmann-json3-dev (parsing the messages)
find_package(PNG REQUIRED)              # Debian: libpng-dev (decoding Chromium's screenshot)

add_library(exodyad_display_testutil STATIC net_test_util.cpp)
target_include_directories(exodyad_display_testutil PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(exodyad_display_testutil PUBLIC civetweb::civetweb Threads::Threads
                      PRIVATE exodyad_warnings)

# The shipped normative reference is made from the simulator's gait pattern (sim layer).
add_library(exodyad_display_normative STATIC normative_reference.cpp)
target_include_directories(exodyad_display_normative PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(exodyad_display_normative PUBLIC exodyad::display exodyad::sim
                      PRIVATE exodyad_warnings)
add_executable(make_normative_reference make_normative_reference.cpp)
target_link_libraries(make_normative_reference PRIVATE exodyad_display_normative exodyad_warnings)
target_compile_definitions(make_normative_reference PRIVATE
  EXODYAD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

exodyad_add_test(test_display_reference SOURCES test_reference.cpp test_messages.cpp
  LIBS exodyad::display exodyad_display_normative nlohmann_json::nlohmann_json)
exodyad_add_test(test_display_server SOURCES test_display_server.cpp
  LIBS exodyad::display exodyad_display_testutil nlohmann_json::nlohmann_json
  LABELS unit threads)
# A real headless Chromium (Debian's chromium) loading the page: a few seconds.
exodyad_add_test(test_display_browser SOURCES test_display_browser.cpp chromium_cdp.cpp
  LIBS exodyad::display exodyad_display_testutil nlohmann_json::nlohmann_json PNG::PNG
  LABELS integration)
