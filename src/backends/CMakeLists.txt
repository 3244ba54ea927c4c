# The engine's bus backends, above the engine and the simulator: the built-in simulated dyad
# (with the simulator's settings and the visual reference's way to the simulated users) and
# SocketCAN interfaces. Whoever creates an engine (the script layer's EngineHost, the CLI, the
# tests) picks one here and hands it to engine::Engine::create.
exodyad_add_layer(backends
  SOURCES simulator_settings.cpp interface_names.cpp simulated_backend.cpp socketcan_backend.cpp
  DEPS exodyad::engine exodyad::sim)
