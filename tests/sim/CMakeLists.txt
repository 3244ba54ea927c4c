exodyad_add_test(test_sim
  SOURCES test_rng_pattern.cpp test_profile.cpp test_sensors.cpp test_plant.cpp
  LIBS exodyad::sim)
# The acceptance walks (10 min of one user, one-minute dyad trials) link the coupling layer and,
# for the trials through WECC, the control layer.
exodyad_add_test(test_sim_walk SOURCES test_walk.cpp
  LIBS exodyad::sim exodyad::coupling exodyad::control)
# Its own binary: it replaces operator new for the whole process to count allocations.
exodyad_add_test(test_sim_noalloc SOURCES test_noalloc.cpp LIBS exodyad::sim)

# The CANopen nodes (x2_nodes*), the dyad runner (sim_dyad*) and `exodyad sim`.
exodyad_add_test(test_x2_nodes SOURCES test_x2_nodes.cpp test_x2_nodes_faults.cpp
  test_x2_commissioning.cpp test_x2_probe.cpp
  LIBS exodyad::sim exodyad::devices)
exodyad_add_test(test_sim_dyad SOURCES test_sim_dyad.cpp LIBS exodyad::sim exodyad::devices
  LABELS unit threads)
exodyad_add_test(test_sim_dyad_alloc SOURCES test_sim_dyad_alloc.cpp
  LIBS exodyad::sim exodyad::devices)
exodyad_add_test(test_sim_cli SOURCES test_sim_cli.cpp)
add_dependencies(test_sim_cli exodyad)

# Visual feedback: the user who sees it tracks it (the display layer's reference).
exodyad_add_test(test_visual_tracking SOURCES test_visual_tracking.cpp
  LIBS exodyad::sim exodyad::coupling exodyad::display)

# Through the control layer's WECC (its engineer's): transparency and command noise in the walk,
# and the paper's dyad (integration: three one-minute trials of two walkers).
exodyad_add_test(test_wecc_walk SOURCES test_wecc_dyad_walk.cpp
  LIBS exodyad::sim exodyad::control)
exodyad_add_test(test_wecc_dyad SOURCES test_wecc_dyad.cpp
  LIBS exodyad::sim exodyad::coupling exodyad::control LABELS integration)
