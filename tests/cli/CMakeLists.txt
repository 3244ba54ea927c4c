# exodyad(1) against the built binary (its --help texts and src/cli/command.hpp), and the
# mandoc lint of every page in man/.
exodyad_add_test(test_cli_man SOURCES test_man_exodyad.cpp test_man_lint.cpp)
add_dependencies(test_cli_man exodyad)
