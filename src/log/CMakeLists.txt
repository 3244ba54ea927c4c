find_package(nlohmann_json 3 REQUIRED)  # Debian: nlohmann-json3-dev (session.json)
exodyad_add_layer(log
  SOURCES event.cpp csv.cpp sha256.cpp session_json.cpp lock_file.cpp file_system.cpp session_writer.cpp
          loop_timing.cpp
  DEPS exodyad::model Threads::Threads PRIVATE nlohmann_json::nlohmann_json)
