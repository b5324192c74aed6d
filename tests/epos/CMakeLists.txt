# tests/epos: the EPOS4 emulator from the bus side (SDO, NMT, heartbeat, EMCY, PDO, CiA 402,
# modes, profile position/velocity, homing, stalls, faults), its EDS export and a fuzz target for the frame handlers.
add_executable(test_epos
  test_sdo_server.cpp
  test_cia402_device.cpp
  test_pdo.cpp
  test_nmt_heartbeat.cpp
  test_faults.cpp
  test_modes.cpp
  test_trapezoidal_profile.cpp
  test_profile_modes.cpp
  test_homing_mode.cpp
  test_stall.cpp
  test_eds_export.cpp
  test_determinism.cpp
  test_commissioning_objects.cpp
)
hip_target(test_epos)
target_link_libraries(test_epos PRIVATE hip_epos fmt::fmt GTest::gtest_main)
hip_unit_tests(test_epos DISCOVERY_TIMEOUT 60 TEST_PREFIX "epos.")

if(TARGET epos-sim)
  add_test(NAME epos.eds_parses
           COMMAND bash -c "\"$<TARGET_FILE:epos-sim>\" --write-eds \"${CMAKE_CURRENT_BINARY_DIR}/epos4_emulator.eds\" && \"${HIP_PYTHON}\" \"${CMAKE_CURRENT_SOURCE_DIR}/check_eds.py\" \"${CMAKE_CURRENT_BINARY_DIR}/epos4_emulator.eds\"")
  add_test(NAME epos.sim_cli_rejects_bad_arguments
           COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/check_epos_sim_cli.sh" "$<TARGET_FILE:epos-sim>")
endif()

# Fuzz target: a deterministic driver for g++ (short by default, long under the label), and
# libFuzzer with sanitizers when clang++ is installed (label long).
add_executable(fuzz_epos_frames fuzz_epos_frames.cpp fuzz_driver.cpp)
hip_target(fuzz_epos_frames)
target_link_libraries(fuzz_epos_frames PRIVATE hip_epos)
add_test(NAME epos.fuzz_frames_short COMMAND fuzz_epos_frames 20000 1)
set_tests_properties(epos.fuzz_frames_short PROPERTIES LABELS unit)
add_dependencies(unit_tests fuzz_epos_frames)
add_test(NAME epos.fuzz_frames_long COMMAND fuzz_epos_frames 2000000 7)
set_tests_properties(epos.fuzz_frames_long PROPERTIES LABELS long TIMEOUT 3600)
add_test(NAME epos.fuzz_frames_libfuzzer
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/run_clang_fuzzer.sh" "${PROJECT_SOURCE_DIR}"
                 "${CMAKE_CURRENT_BINARY_DIR}/libfuzzer" 2000000)
set_tests_properties(epos.fuzz_frames_libfuzzer PROPERTIES LABELS long TIMEOUT 3600)

# A third-party master (python-can) against epos-sim on the software bus, in a network
# namespace of its own like the hal multicast tests (label python, as there).
if(TARGET epos-sim)
  add_test(NAME epos.python_can_master
           COMMAND ${PROJECT_SOURCE_DIR}/tests/hal/run_in_netns.sh ${HIP_PYTHON}
                   ${CMAKE_CURRENT_SOURCE_DIR}/python_master.py $<TARGET_FILE:epos-sim>)
  set_tests_properties(epos.python_can_master PROPERTIES LABELS python TIMEOUT 60)
endif()

add_executable(bench_epos bench_epos.cpp)
hip_target(bench_epos)
target_link_libraries(bench_epos PRIVATE hip_epos benchmark::benchmark)
add_test(NAME epos.bench COMMAND bench_epos --benchmark_min_time=0.01)
set_tests_properties(epos.bench PROPERTIES LABELS bench)
