exodyad_add_test(test_engine
  SOURCES test_clock.cpp test_queue_snapshot.cpp test_supervisor.cpp
          test_supervisor_manpage.cpp test_loop_parts.cpp
  LIBS exodyad::backends
  LABELS unit threads)
# Its own binary: it replaces the global operator new (which is also why ThreadSanitizer, whose
# runtime defines it, cannot link it).
exodyad_add_test(test_engine_alloc SOURCES test_alloc.cpp LIBS exodyad::backends)
