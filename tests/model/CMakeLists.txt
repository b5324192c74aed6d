# tests/model: kinematics, Jacobians, dynamics, parameters, TOML loader and workspace of the
# mechanism model (firmware/model). All fast; run with ctest -R '^model\.'.
add_executable(model_tests
  test_kinematics.cpp
  test_jacobian.cpp)
hip_target(model_tests)
target_link_libraries(model_tests PRIVATE hip_model GTest::gtest_main)
gtest_discover_tests(model_tests TEST_PREFIX model. DISCOVERY_TIMEOUT 60)
