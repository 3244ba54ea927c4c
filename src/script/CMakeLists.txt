# The Lua layer: sandbox, schemas, the protocol language and its scheduler, hardware descriptions,
# and the engine-backed ProtocolHost (engine_host) that `exodyad run` drives.
exodyad_add_layer(script
  SOURCES lua_api.cpp liveness.cpp sandbox.cpp sandbox_guards.cpp input_file.cpp text.cpp suggest.cpp
          schema.cpp limits.cpp coupling_spec.cpp
          protocol_api.cpp protocol_runner.cpp timeline.cpp virtual_host.cpp returned_table.cpp
          table_lines.cpp hardware.cpp hardware_schema.cpp user_profiles.cpp engine_host.cpp
          engine_host_display.cpp
          repl.cpp repl_lua.cpp repl_commands.cpp repl_params.cpp repl_line_reader.cpp
  DEPS exodyad::coupling exodyad::engine exodyad::backends exodyad::display PkgConfig::LUA
       PkgConfig::LIBEDIT)
# Simulated users (hw/users/*.lua) are always available: the backends bring the sim layer.
target_compile_definitions(exodyad_script PUBLIC EXODYAD_SCRIPT_SIM_USERS=1)
