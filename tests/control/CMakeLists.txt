exodyad_add_test(test_control_qp
  SOURCES test_active_set_qp.cpp
  LIBS exodyad::control)
exodyad_add_test(test_control_ipopt
  SOURCES test_ipopt_solver.cpp
  LIBS exodyad::control Threads::Threads
  LABELS unit threads)
exodyad_add_test(test_control_signals
  SOURCES test_signals.cpp test_gait_estimator.cpp test_kinematic_kalman.cpp
  LIBS exodyad::control)
exodyad_add_test(test_control_wecc
  SOURCES test_wecc.cpp
  LIBS exodyad::control)
exodyad_add_test(test_control_agreement
  SOURCES test_agreement_unit.cpp
  LIBS exodyad::control)
exodyad_add_test(test_control_agreement_full
  SOURCES test_agreement_integration.cpp
  LIBS exodyad::control
  LABELS integration)
exodyad_add_test(test_control_plant
  SOURCES test_wecc_plant.cpp
  LIBS exodyad::control)
exodyad_add_test(test_control_no_allocation
  SOURCES test_no_allocation.cpp
  LIBS exodyad::control)
exodyad_add_test(test_control_estimator
  SOURCES test_state_estimator.cpp
  LIBS exodyad::control)
