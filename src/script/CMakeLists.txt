# The Lua layer: the sandbox, schemas, input files and messages (the Lua core), and the protocol
# language on it: its API, the scheduler, the timeline, coupling specs, the safety limits and the
# virtual host of the dry run. Nothing here knows the engine: a protocol drives a ProtocolHost.
exodyad_add_layer(script
  SOURCES lua_api.cpp liveness.cpp sandbox.cpp sandbox_guards.cpp input_file.cpp text.cpp suggest.cpp
          schema.cpp returned_table.cpp table_lines.cpp
          limits.cpp coupling_spec.cpp
          protocol_api.cpp protocol_runner.cpp timeline.cpp virtual_host.cpp
  DEPS exodyad::coupling exodyad::model exodyad::log PkgConfig::LUA)
