# The session host: EngineHost, the ProtocolHost over the real-time engine that `exodyad run` and
# the REPL drive (session folder, bus locks, visual feedback), and the operator's side of a run
# (the status line, the prompts' answers).
exodyad_add_layer(host
  SOURCES calibrator.cpp engine_host.cpp engine_host_display.cpp operator_start.cpp
          operator_terminal.cpp
  DEPS exodyad::hardware exodyad::script exodyad::engine exodyad::backends exodyad::display exodyad::log
       exodyad::model exodyad::sim)
