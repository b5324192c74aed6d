# tests/app: the controller node (firmware/app) against emulated EPOS4 drives in lockstep, the
# no-allocation check, the DBC decode of the status frames, the two-process run of hip-firmware
# against epos-sim over the software bus, and the cycle benchmark (label bench).
if(NOT (TARGET hip_app AND TARGET hip_epos AND TARGET hip_hal_virtual))
  return()
endif()

add_executable(test_app test_controller_node.cpp test_status_dbc.cpp)
target_link_libraries(test_app PRIVATE hip_app hip_epos hip_hal_virtual GTest::gtest_main)
target_compile_definitions(test_app PRIVATE HIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
hip_target(test_app)
gtest_discover_tests(test_app TEST_PREFIX "app." DISCOVERY_TIMEOUT 60)

# Its own binary: operator new is replaced to count allocations.
add_executable(test_app_no_alloc test_no_allocation.cpp)
target_link_libraries(test_app_no_alloc PRIVATE hip_app hip_epos hip_hal_virtual hip_test_allocation_counter GTest::gtest_main)
hip_target(test_app_no_alloc)
gtest_discover_tests(test_app_no_alloc TEST_PREFIX "app." DISCOVERY_TIMEOUT 60)

add_executable(bench_app bench_app.cpp)
target_link_libraries(bench_app PRIVATE hip_app hip_epos hip_hal_virtual benchmark::benchmark)
hip_target(bench_app)
add_test(NAME app.bench COMMAND bench_app --benchmark_min_time=0.01)
set_tests_properties(app.bench PROPERTIES LABELS bench)

# Two processes over the software bus (UDP multicast on loopback, in a network namespace of its
# own where the kernel allows one: tests/hal/run_in_netns.sh).
if(TARGET hip-firmware AND TARGET epos-sim)
  set(HIP_NETNS ${PROJECT_SOURCE_DIR}/tests/hal/run_in_netns.sh)
  add_test(NAME app.two_process
           COMMAND ${HIP_NETNS} ${HIP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/two_process.py
                   $<TARGET_FILE:hip-firmware> $<TARGET_FILE:epos-sim> 3
                   ${CMAKE_CURRENT_SOURCE_DIR}/bare_motors.toml)
  set_tests_properties(app.two_process PROPERTIES TIMEOUT 60)
  add_test(NAME app.two_process_jitter_long
           COMMAND ${HIP_NETNS} ${HIP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/two_process.py
                   $<TARGET_FILE:hip-firmware> $<TARGET_FILE:epos-sim> 60
                   ${CMAKE_CURRENT_SOURCE_DIR}/bare_motors.toml)
  set_tests_properties(app.two_process_jitter_long PROPERTIES LABELS long TIMEOUT 180)
  add_test(NAME app.firmware_bad_arguments
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_firmware_cli.sh $<TARGET_FILE:hip-firmware>)
endif()
