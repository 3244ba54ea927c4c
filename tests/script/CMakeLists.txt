# Script layer: sandbox, schemas, the protocol language against VirtualHost, protocols/, the
# bad-protocol catalogue (bad/), hardware descriptions, `exodyad check`, and the man pages'
# keys against the schemas.
exodyad_add_test(test_script
  SOURCES test_schema.cpp test_sandbox.cpp test_sandbox_guards.cpp test_protocols.cpp
          test_bad_protocols.cpp test_hardware.cpp test_man_pages.cpp test_input_files.cpp
  LIBS exodyad::script)

# The hardware description as the engine's whole configuration, and the engine-backed host.
exodyad_add_test(test_script_hw SOURCES test_hw_keys.cpp LIBS exodyad::script)
exodyad_add_test(test_script_host SOURCES test_engine_host.cpp LIBS exodyad::script
  LABELS unit threads)
exodyad_add_test(test_script_digest SOURCES test_session_digest.cpp LIBS exodyad::script
                 LABELS integration)

exodyad_add_test(test_script_cli SOURCES test_check_cli.cpp LIBS exodyad::script)
add_dependencies(test_script_cli exodyad)

# `exodyad run`, the built binary: the paper's session (shortened) on the stepped clock, bad input,
# Ctrl-C of a real-time run; a folder or a bus another run holds, a full disk, a closed stdout.
exodyad_add_test(test_script_run_cli SOURCES test_run_cli.cpp test_run_cli_session.cpp
  LIBS exodyad::script
  LABELS integration threads)
add_dependencies(test_script_run_cli exodyad)

exodyad_add_test(test_script_users SOURCES test_user_profiles.cpp LIBS exodyad::script)

# The REPL (issue 9): vocabulary, keys and change rules, printing (unit); the built binary on a
# pseudo-terminal and a pipe against the simulated dyad in real time (integration).
exodyad_add_test(test_script_repl SOURCES test_repl.cpp LIBS exodyad::script)
exodyad_add_test(test_script_repl_pty SOURCES test_repl_pty.cpp LIBS exodyad::script
  LABELS integration threads)
target_link_libraries(test_script_repl_pty PRIVATE util)
add_dependencies(test_script_repl_pty exodyad)
