# Hardware descriptions (hw/*.lua) and simulated users (hw/users/*.lua): Lua files read with the
# script layer's schemas into the engine's whole configuration, engine::DyadConfig.
exodyad_add_layer(hardware
  SOURCES calibration.cpp hardware.cpp hardware_schema.cpp user_profiles.cpp
  DEPS exodyad::script exodyad::engine exodyad::backends exodyad::devices exodyad::display exodyad::model
       exodyad::sim)
