# tests/control: unit tests of the control core, the closed-loop sanity test against the model's
# forward dynamics, the zero-allocation check and the control-step benchmark.
add_executable(test_control
  test_trajectory.cpp
  test_pid.cpp
  test_supervisor.cpp
  test_mode_machine.cpp
  test_timing.cpp
  test_controller.cpp)
target_link_libraries(test_control PRIVATE hip_control GTest::gtest_main Threads::Threads)
target_include_directories(test_control PRIVATE ${PROJECT_SOURCE_DIR})
hip_target(test_control)
gtest_discover_tests(test_control DISCOVERY_TIMEOUT 60)
