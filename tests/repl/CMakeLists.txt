# The REPL: vocabulary, keys and change rules, printing (unit); the built binary on a
# pseudo-terminal and a pipe against the simulated dyad in real time (integration).
exodyad_add_test(test_repl SOURCES test_repl.cpp LIBS exodyad::repl)
exodyad_add_test(test_repl_pty SOURCES test_repl_pty.cpp LABELS integration threads)
target_link_libraries(test_repl_pty PRIVATE util)
add_dependencies(test_repl_pty exodyad)
