exodyad_add_test(test_canopen
  SOURCES test_sdo.cpp test_nmt_heartbeat.cpp test_pdo_sync_emcy.cpp test_cia402.cpp
          test_object_dictionary.cpp test_abort_connection.cpp
  LIBS exodyad::canopen
  LABELS unit threads)
# Its own binary: it replaces the global operator new (which is also why ThreadSanitizer, whose
# runtime defines it, cannot link it).
exodyad_add_test(test_canopen_alloc SOURCES test_no_allocation.cpp LIBS exodyad::canopen)
