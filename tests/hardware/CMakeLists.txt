# Hardware descriptions: loading and refusing them, their files, every key of engine::DyadConfig,
# and the simulated users' profiles.
exodyad_add_test(test_hardware SOURCES test_hardware.cpp test_hardware_files.cpp
  LIBS exodyad::hardware)
exodyad_add_test(test_hardware_keys SOURCES test_hw_keys.cpp LIBS exodyad::hardware)
exodyad_add_test(test_hardware_users SOURCES test_user_profiles.cpp LIBS exodyad::hardware)
