# tests/control: unit tests of the control core, the closed-loop sanity test against the model's
# forward dynamics, the zero-allocation check and the control-step benchmark.
add_executable(test_control
  test_trajectory.cpp
  test_pid.cpp
  test_supervisor.cpp
  test_mode_machine.cpp
  test_timing.cpp
  test_controller.cpp
  test_controller_faults.cpp
  test_move_duration.cpp
  test_cached_exp.cpp
  test_quintic_peaks.cpp)
target_link_libraries(test_control PRIVATE hip_control GTest::gtest_main Threads::Threads)
target_include_directories(test_control PRIVATE ${PROJECT_SOURCE_DIR})
hip_target(test_control)
hip_unit_tests(test_control DISCOVERY_TIMEOUT 60)

# Its own binary: it replaces the global operator new to count allocations during the steps.
add_executable(test_control_alloc test_allocation.cpp)
target_link_libraries(test_control_alloc PRIVATE hip_control hip_test_allocation_counter GTest::gtest_main)
target_include_directories(test_control_alloc PRIVATE ${PROJECT_SOURCE_DIR})
hip_target(test_control_alloc)
# GCC 12 flags malloc/free inside a replaced operator new/delete pair as mismatched: they match.
target_compile_options(test_control_alloc PRIVATE -Wno-mismatched-new-delete)
hip_unit_tests(test_control_alloc DISCOVERY_TIMEOUT 60)

add_executable(bench_control bench_control.cpp)
target_link_libraries(bench_control PRIVATE hip_control)
target_include_directories(bench_control PRIVATE ${PROJECT_SOURCE_DIR})
hip_target(bench_control)
add_test(NAME control_bench_step COMMAND bench_control --steps 2000)
set_tests_properties(control_bench_step PROPERTIES LABELS bench)
