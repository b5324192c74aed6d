# tests/app: the controller node (firmware/app) against emulated EPOS4 drives in lockstep, the
# no-allocation check, the DBC decode of the status frames, the two-process run of hip-firmware
# against epos-sim over the software bus, and the cycle benchmark (label bench).
if(NOT (TARGET hip_app AND TARGET hip_epos AND TARGET hip_hal_virtual))
  return()
endif()

add_executable(test_app test_controller_node.cpp test_status_dbc.cpp test_event_traffic.cpp test_param_store.cpp
  test_param_upload.cpp test_operator_status.cpp test_capture.cpp test_step_command.cpp)
target_link_libraries(test_app PRIVATE hip_app hip_sim_lockstep hip_epos hip_hal_virtual hip_model_toml GTest::gtest_main)
target_compile_definitions(test_app PRIVATE HIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
hip_target(test_app)
hip_unit_tests(test_app TEST_PREFIX "app." DISCOVERY_TIMEOUT 60)

# Its own binary: operator new is replaced to count allocations.
add_executable(test_app_no_alloc test_no_allocation.cpp)
target_link_libraries(test_app_no_alloc PRIVATE hip_app hip_sim_lockstep hip_epos hip_hal_virtual hip_test_allocation_counter GTest::gtest_main)
hip_target(test_app_no_alloc)
hip_unit_tests(test_app_no_alloc TEST_PREFIX "app." DISCOVERY_TIMEOUT 60)

add_executable(bench_app bench_app.cpp)
target_link_libraries(bench_app PRIVATE hip_app hip_sim_lockstep hip_epos hip_hal_virtual benchmark::benchmark)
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
                   ${PROJECT_SOURCE_DIR}/config/epos_sim_bare_rotors.toml)
  set_tests_properties(app.two_process PROPERTIES TIMEOUT 60)
  add_test(NAME app.two_process_jitter_long
           COMMAND ${HIP_NETNS} ${HIP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/two_process.py
                   $<TARGET_FILE:hip-firmware> $<TARGET_FILE:epos-sim> 60
                   ${PROJECT_SOURCE_DIR}/config/epos_sim_bare_rotors.toml)
  set_tests_properties(app.two_process_jitter_long PROPERTIES LABELS long TIMEOUT 180)
  add_test(NAME app.firmware_bad_arguments
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_firmware_cli.sh $<TARGET_FILE:hip-firmware>)
endif()

# The real-time robustness benchmark (bench_fault_rate.py): faults per hour of hip-firmware +
# hip-sim, idle and moving, with and without stress-ng beside them, with and without SCHED_FIFO.
# The full table (eight cells of 60 s) is labelled long; the default form runs one cell for
# 10 s, so that the script keeps working; neither asserts a rate.
if(TARGET hip-firmware AND TARGET hip-sim AND TARGET hipctl)
  add_test(NAME app.bench_fault_rate
           COMMAND ${PROJECT_SOURCE_DIR}/tests/hal/run_in_netns.sh ${HIP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/bench_fault_rate.py
                   $<TARGET_FILE:hip-firmware> $<TARGET_FILE:hip-sim> $<TARGET_FILE:hipctl>
                   ${PROJECT_SOURCE_DIR}/config/leg_payload.toml --seconds 10 --cells idle-stress-fifo)
  set_tests_properties(app.bench_fault_rate PROPERTIES LABELS "bench;realtime" TIMEOUT 120 RUN_SERIAL TRUE
                       PASS_REGULAR_EXPRESSION "idle-stress-fifo .*(faults/h|never enabled)")
  add_test(NAME app.bench_fault_rate_table
           COMMAND ${PROJECT_SOURCE_DIR}/tests/hal/run_in_netns.sh ${HIP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/bench_fault_rate.py
                   $<TARGET_FILE:hip-firmware> $<TARGET_FILE:hip-sim> $<TARGET_FILE:hipctl>
                   ${PROJECT_SOURCE_DIR}/config/leg_payload.toml --seconds 60)
  set_tests_properties(app.bench_fault_rate_table PROPERTIES LABELS "bench;long" TIMEOUT 1500 RUN_SERIAL TRUE)
endif()

# Two processes over vcan0 inside Debian's stock kernel under QEMU (scripts/vcan-vm, label vcan):
# hip-firmware and hip-sim (the drives and the Simbody plant). The VM's busybox initramfs has no
# libc, so hip-firmware goes in as a static variant built from the same sources (the normal
# executable stays dynamic). Debian ships toml++ as a shared library only, so the static variant
# compiles it header-only (TOML_HEADER_ONLY=1: hip_model_toml rebuilt from its source for that).
# hip-sim cannot be static (Simbody is libSimTK*.so only): run_vcan_two_process.sh copies it in with
# the libraries ldd resolves for it. Not in sanitizer builds (no static sanitizers).
# The VM's guest time comes from the instruction count (run-vm.sh --icount 0: 1 ns per guest
# instruction, idle time skipped), so the host's load does not show up as guest jitter and the
# firmware keeps the CAN feedback tolerance; the timing figures are printed, never asserted.
if(TARGET hip-firmware AND TARGET hip-sim AND NOT HIP_SANITIZE)
  get_target_property(_vcan_toml_dir hip_model_toml SOURCE_DIR)
  add_library(hip_model_toml_static STATIC ${_vcan_toml_dir}/params_toml.cpp)
  hip_target(hip_model_toml_static)
  target_link_libraries(hip_model_toml_static PUBLIC hip_model PRIVATE hip_hal_linux)
  target_compile_definitions(hip_model_toml_static PRIVATE TOML_HEADER_ONLY=1)

  get_target_property(_vcan_fw_dir hip-firmware SOURCE_DIR)
  add_executable(hip-firmware-static ${_vcan_fw_dir}/main.cpp ${_vcan_fw_dir}/rt_setup.cpp
                 ${_vcan_fw_dir}/file_param_storage.cpp)
  hip_target(hip-firmware-static)
  target_link_libraries(hip-firmware-static PRIVATE hip_app hip_hal_linux hip_model_toml_static CLI11::CLI11 Threads::Threads)
  target_link_options(hip-firmware-static PRIVATE -static)

  add_test(NAME app.two_process_vcan
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_vcan_two_process.sh ${PROJECT_SOURCE_DIR}/scripts/vcan-vm/run-vm.sh
                   ${CMAKE_BINARY_DIR}/vcan-vm-cache $<TARGET_FILE:hip-firmware-static> $<TARGET_FILE:hip-sim>
                   ${CMAKE_CURRENT_SOURCE_DIR}/vcan_two_process.sh)
  set_tests_properties(app.two_process_vcan PROPERTIES LABELS vcan SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()
