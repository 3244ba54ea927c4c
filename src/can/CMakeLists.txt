exodyad_add_layer(can
  SOURCES bus.cpp bitload.cpp virtual_bus.cpp error_frame.cpp frame_text.cpp socketcan_bus.cpp
          pcap_writer.cpp
  DEPS Threads::Threads PkgConfig::SOCKETCAN)
