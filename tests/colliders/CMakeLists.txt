# tait_colliders: loading, checks, surface sampling, inside test and distance field against
# analytic shapes and the meshes in data/meshes/.
tait_add_test(test_colliders SOURCES test_colliders.cpp LIBS tait_colliders)
