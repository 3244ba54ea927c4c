# The visual feedback display: reference ankle trajectories, and an embedded
# civetweb HTTP/WebSocket server that streams the user's ankle to a full-screen page.
set(_web_files index.html display.js display.css)
set(_web_paths "")
foreach(f IN LISTS _web_files)
  list(APPEND _web_paths ${CMAKE_CURRENT_SOURCE_DIR}/web/${f})
endforeach()
list(JOIN _web_files "," _web_list)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/web_assets_data.cpp
  COMMAND ${CMAKE_COMMAND} -DINPUT_DIR=${CMAKE_CURRENT_SOURCE_DIR}/web -DFILES=${_web_list}
          -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/web_assets_data.cpp
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_web.cmake
  DEPENDS ${_web_paths} ${CMAKE_CURRENT_SOURCE_DIR}/embed_web.cmake
  COMMENT "Embedding the display page (src/display/web)"
  VERBATIM)

exodyad_add_layer(display
  SOURCES reference_trajectory.cpp feedback.cpp web_assets.cpp display_server.cpp
          ${CMAKE_CURRENT_BINARY_DIR}/web_assets_data.cpp
  DEPS exodyad::model civetweb::civetweb Threads::Threads)
