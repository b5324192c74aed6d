# tests/model: kinematics, Jacobians, dynamics, parameters, TOML loader and workspace of the
# mechanism model (firmware/model). All fast; run with ctest -R '^model\.'.
add_executable(model_tests
  test_kinematics.cpp
  test_jacobian.cpp
  test_dynamics.cpp
  test_params_toml.cpp
  test_sizing.cpp
  test_workspace.cpp)
hip_target(model_tests)
target_link_libraries(model_tests PRIVATE hip_model hip_model_toml GTest::gtest_main)
target_compile_definitions(model_tests PRIVATE HIP_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
gtest_discover_tests(model_tests TEST_PREFIX model. DISCOVERY_TIMEOUT 60)

# Its own executable: EIGEN_RUNTIME_NO_MALLOC changes Eigen's inline allocators, and sharing
# instantiations with other translation units could link the unguarded ones.
add_executable(model_no_heap_tests test_no_heap.cpp)
hip_target(model_no_heap_tests)
target_link_libraries(model_no_heap_tests PRIVATE hip_model GTest::gtest_main)
gtest_discover_tests(model_no_heap_tests TEST_PREFIX model. DISCOVERY_TIMEOUT 60)
