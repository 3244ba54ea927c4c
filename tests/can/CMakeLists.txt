exodyad_add_test(test_can
  SOURCES test_bitload.cpp test_virtual_bus.cpp test_frame_text.cpp test_error_frame.cpp
          test_pcap_writer.cpp
          test_socketcan_bus.cpp
  LIBS exodyad::can
  LABELS unit threads)

# Runs the exodyad binary (path under EXODYAD_BINARY_DIR): build it first.
exodyad_add_test(test_can_cli SOURCES test_cli_bus.cpp)
add_dependencies(test_can_cli exodyad)
