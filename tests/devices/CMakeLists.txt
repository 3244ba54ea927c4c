exodyad_add_test(test_devices SOURCES test_units.cpp test_config.cpp LIBS exodyad::devices)
# A recorded start-up and PDO traffic of a simulated X2, decoded by Wireshark's CANopen dissector
# (tshark): interoperability evidence from a decoder that is not this project's.
exodyad_add_test(test_tshark_interop SOURCES test_tshark_interop.cpp
  LIBS exodyad::sim exodyad::devices)
