# One static library per layer (see the layer table in README.md).
# A layer's CMakeLists.txt calls exodyad_add_layer(NAME SOURCES ... DEPS ...).
function(exodyad_add_layer name)
  cmake_parse_arguments(L "" "" "SOURCES;DEPS" ${ARGN})
  add_library(exodyad_${name} STATIC ${L_SOURCES})
  add_library(exodyad::${name} ALIAS exodyad_${name})
  target_include_directories(exodyad_${name} PUBLIC
    ${PROJECT_SOURCE_DIR}/src ${PROJECT_BINARY_DIR}/generated)
  target_link_libraries(exodyad_${name} PUBLIC ${L_DEPS} PRIVATE exodyad_warnings)
endfunction()

foreach(layer can canopen model control coupling sim devices log analysis display
              engine backends script hardware host repl cli)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/CMakeLists.txt)
    add_subdirectory(${layer})
  endif()
endforeach()
