# tests/canopen: the CANopen master (firmware/canopen): unit tests, golden CAN transcripts,
# master against the EPOS4 emulator over the virtual bus, and the PDO decoder fuzz target.
add_executable(test_canopen
  test_bus_load.cpp
  test_cia402_drive.cpp
  test_heartbeat_emcy.cpp
  test_pdo_codec.cpp
  test_sdo_client.cpp
  test_units.cpp
)
target_link_libraries(test_canopen PRIVATE hip_canopen GTest::gtest_main)
hip_target(test_canopen)
gtest_discover_tests(test_canopen TEST_PREFIX "canopen." DISCOVERY_TIMEOUT 60)

# Master against the EPOS4 emulator over the virtual bus, and the golden transcripts.
if(TARGET hip_epos AND TARGET hip_hal_virtual)
  add_executable(test_canopen_integration
    test_golden.cpp
    test_master_emulator.cpp
  )
  target_link_libraries(test_canopen_integration PRIVATE hip_canopen hip_epos hip_hal_virtual GTest::gtest_main)
  target_compile_definitions(test_canopen_integration PRIVATE
    HIP_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")
  hip_target(test_canopen_integration)
  gtest_discover_tests(test_canopen_integration TEST_PREFIX "canopen." DISCOVERY_TIMEOUT 60)
endif()
