# Script layer: sandbox, schemas, input files and text, the protocol language against VirtualHost,
# protocols/ and the bad-protocol catalogue (bad/).
exodyad_add_test(test_script
  SOURCES test_schema.cpp test_sandbox.cpp test_sandbox_guards.cpp test_protocols.cpp
          test_bad_protocols.cpp test_input_files.cpp
  LIBS exodyad::script)

# The session digest: a short protocol through the whole chain (hardware description, EngineHost,
# engine, simulated dyad, session writer) must write the bytes recorded before the refactorings.
exodyad_add_test(test_script_digest SOURCES test_session_digest.cpp
                 LIBS exodyad::host exodyad::hardware exodyad::script
                 LABELS integration)
