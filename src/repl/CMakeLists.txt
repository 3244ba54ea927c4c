# The REPL: a Lua prompt on the script thread next to the running engine (`exodyad repl`,
# `exodyad run --repl`): its words, parameter changes, printing and the line reader (libedit).
exodyad_add_layer(repl
  SOURCES repl.cpp repl_lua.cpp repl_commands.cpp repl_params.cpp repl_line_reader.cpp
  DEPS exodyad::host exodyad::script exodyad::coupling PkgConfig::LIBEDIT)
