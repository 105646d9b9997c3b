# Hard cases (issue 7): inputs at the edge of what each stage handles must give finite, valid
# output. The solver cases are added here by the lead; reconstruction cases are below.
tait_add_test(test_hard_reconstruct
  SOURCES test_hard_reconstruct.cpp
  LIBS tait_reconstruct tait_core)
target_include_directories(test_hard_reconstruct PRIVATE ${PROJECT_SOURCE_DIR}/tests/reconstruct)
# Solver cases (test_hard_sim.cpp; the deep column, minutes long, in the slow suite).
tait_add_test(test_hard_sim SOURCES test_hard_sim.cpp LIBS tait_sim)
tait_add_test(test_hard_sim_slow SOURCES test_hard_sim_slow.cpp LIBS tait_sim LABEL slow)
# A flat impact against pressure-impulse theory (pressure_impulse.h), with each pressure solver.
tait_add_test(test_hard_flat_impact SOURCES test_flat_impact.cpp LIBS tait_sim)
