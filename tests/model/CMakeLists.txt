exodyad_add_test(test_model
  SOURCES test_dynamics.cpp test_kinematics.cpp test_parameters.cpp test_loading.cpp
          test_refusal.cpp
  LIBS exodyad::model)
# Its own binary: it interposes malloc for the whole process to count allocations.
exodyad_add_test(test_model_noalloc
  SOURCES test_noalloc.cpp
  LIBS exodyad::model)
