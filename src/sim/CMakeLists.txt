# The simulated dyad: its physics (walkers, exo plant, sensors), its X2s' CANopen nodes
# (x2_nodes*) and the dyad runner (sim_dyad*).
exodyad_add_layer(sim
  SOURCES gait_pattern.cpp user_profile.cpp walker.cpp sensors.cpp impact.cpp simulated_exo.cpp
          x2_nodes.cpp sim_dyad.cpp
  DEPS exodyad::model Eigen3::Eigen exodyad::devices exodyad::canopen Threads::Threads)
