exodyad_add_test(test_log
  SOURCES test_sha256.cpp test_ring.cpp test_event.cpp test_csv.cpp test_session_writer.cpp
          test_lock_file.cpp test_loop_timing.cpp
  LIBS exodyad::log
  LABELS unit threads)
