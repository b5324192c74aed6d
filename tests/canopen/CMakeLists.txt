# tests/canopen: the CANopen master (firmware/canopen): unit tests, golden CAN transcripts,
# master against the EPOS4 emulator over the virtual bus, and the PDO decoder fuzz target.
add_executable(test_canopen
  test_bus_load.cpp
  test_cia402_drive.cpp
  test_drive_config.cpp
  test_heartbeat_emcy.cpp
  test_pdo_codec.cpp
  test_sdo_client.cpp
  test_units.cpp
)
target_link_libraries(test_canopen PRIVATE hip_canopen GTest::gtest_main)
hip_target(test_canopen)
hip_unit_tests(test_canopen TEST_PREFIX "canopen." DISCOVERY_TIMEOUT 60)

# Master against the EPOS4 emulator over the virtual bus, and the golden transcripts.
if(TARGET hip_epos AND TARGET hip_hal_virtual)
  add_executable(test_canopen_integration
    test_golden.cpp
    test_master_emulator.cpp
    test_torque_probe.cpp
  )
  target_link_libraries(test_canopen_integration PRIVATE hip_canopen hip_sim_lockstep hip_epos hip_hal_virtual hip_sim_bus GTest::gtest_main)
  target_compile_definitions(test_canopen_integration PRIVATE
    HIP_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")
  hip_target(test_canopen_integration)
  hip_unit_tests(test_canopen_integration TEST_PREFIX "canopen." DISCOVERY_TIMEOUT 60)
endif()

# Fuzz target for the PDO decoder: a deterministic g++ driver (short by default, long labelled
# `long`), and a real libFuzzer build through clang++ (fuzz_clang.sh; scripts/setup installs it).
add_executable(fuzz_pdo_decoder_driver fuzz_pdo_decoder.cpp fuzz_driver.cpp)
target_link_libraries(fuzz_pdo_decoder_driver PRIVATE hip_canopen)
hip_target(fuzz_pdo_decoder_driver)
add_test(NAME canopen.fuzz_pdo_decoder_short COMMAND fuzz_pdo_decoder_driver 1000000 4)
set_tests_properties(canopen.fuzz_pdo_decoder_short PROPERTIES LABELS unit)
add_dependencies(unit_tests fuzz_pdo_decoder_driver)
add_test(NAME canopen.fuzz_pdo_decoder_long COMMAND fuzz_pdo_decoder_driver 50000000 5)
set_tests_properties(canopen.fuzz_pdo_decoder_long PROPERTIES LABELS long)
find_program(HIP_CLANGXX NAMES clang++ clang++-14)
if(NOT HIP_CLANGXX)
  # Fail loudly rather than leave the libFuzzer run out of the suite.
  add_test(NAME canopen.fuzz_pdo_decoder_libfuzzer
           COMMAND ${CMAKE_COMMAND} -E echo "clang++ not found (Debian packages clang, libclang-rt-14-dev): run scripts/setup")
  set_tests_properties(canopen.fuzz_pdo_decoder_libfuzzer PROPERTIES WILL_FAIL ON)
else()
  add_test(NAME canopen.fuzz_pdo_decoder_libfuzzer
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_clang.sh ${HIP_CLANGXX} ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/libfuzzer 20000)
  add_test(NAME canopen.fuzz_pdo_decoder_libfuzzer_long
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_clang.sh ${HIP_CLANGXX} ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/libfuzzer_long 5000000)
  set_tests_properties(canopen.fuzz_pdo_decoder_libfuzzer_long PROPERTIES LABELS long)
endif()

# hipctl busload: the command's JSON carries the figures of bus_load.hpp.
if(TARGET hipctl)
  add_test(NAME canopen.hipctl_busload_json
           COMMAND ${HIP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_busload.py $<TARGET_FILE:hipctl>)
endif()
