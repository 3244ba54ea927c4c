# The real-time loop for the dyad: clocks, commands, supervisor, snapshot, log rows. It drives
# whatever BusBackend it is given (src/backends builds them) and does not link the simulator.
exodyad_add_layer(engine
  SOURCES dyad_config.cpp clock.cpp realtime.cpp supervisor.cpp engine.cpp engine_tick.cpp
          torque_states.cpp trial_book.cpp tick_log.cpp session_end.cpp command_handler.cpp
  DEPS exodyad::devices exodyad::control exodyad::coupling exodyad::log Threads::Threads)
