# exodyad(1) against the built binary (its --help texts and src/cli/command.hpp), the mandoc
# lint of every page in man/, and how mandoc parses and renders them.
exodyad_add_test(test_cli_man SOURCES test_man_exodyad.cpp test_man_lint.cpp test_man_render.cpp)
add_dependencies(test_cli_man exodyad)

# README.md's Quick start verbatim (its commands read from the README) from a copy of the
# repository: the paper's whole session on the stepped clock and its report, 20-85 s, ~360 MB
# written with fdatasync. Alone: beside it the real-time engine tests missed their deadlines.
exodyad_add_test(test_cli_readme SOURCES test_readme.cpp LIBS exodyad::log LABELS integration
  RUN_SERIAL)
add_dependencies(test_cli_readme exodyad)

# The man pages' keys against the schemas: the protocol API, hardware descriptions, user profiles.
exodyad_add_test(test_cli_man_keys SOURCES test_man_pages.cpp LIBS exodyad::hardware)

# `exodyad check`, the built binary.
exodyad_add_test(test_cli_check SOURCES test_check_cli.cpp)
add_dependencies(test_cli_check exodyad)

# `exodyad run`, the built binary: the paper's session (shortened) on the stepped clock, bad input,
# Ctrl-C of a real-time run; a folder or a bus another run holds, a full disk, a closed stdout.
exodyad_add_test(test_cli_run SOURCES test_run_cli.cpp test_run_cli_session.cpp
  LIBS exodyad::host
  LABELS integration threads)
add_dependencies(test_cli_run exodyad)

# `exodyad calibrate` and run's refusal of real exos without a calibration, the built binary.
exodyad_add_test(test_cli_calibrate SOURCES test_calibrate_cli.cpp LABELS integration)
add_dependencies(test_cli_calibrate exodyad)
