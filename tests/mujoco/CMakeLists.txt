# tests/mujoco: the MuJoCo model of the hip joint (generated from the parameters) and the third
# independent check of the dynamics (MuJoCo's closed-loop inverse dynamics vs firmware/model).
add_executable(test_mujoco
  test_mechanism_model.cpp
  test_inverse_dynamics.cpp
  test_body_frames.cpp)
target_link_libraries(test_mujoco PRIVATE hip_mujoco_model GTest::gtest_main)
hip_target(test_mujoco)
gtest_discover_tests(test_mujoco TEST_PREFIX "mujoco." DISCOVERY_TIMEOUT 60)

# Benchmark: the model's IK, FK, J and inverse dynamics against MuJoCo's, side by side in one run.
# The ctest entry is the short form (label bench): it cannot fail on timing.
add_executable(bench_model bench_model.cpp)
target_link_libraries(bench_model PRIVATE hip_mujoco_model benchmark::benchmark)
hip_target(bench_model)
add_test(NAME mujoco.bench_model COMMAND bench_model --benchmark_min_time=0.01)
set_tests_properties(mujoco.bench_model PROPERTIES LABELS bench)
