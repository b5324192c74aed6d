# tests/host_tools: hipctl run as a user runs it (exit codes, printed output, files written).
add_executable(test_hipctl_model test_hipctl_model.cpp)
hip_target(test_hipctl_model)
target_link_libraries(test_hipctl_model PRIVATE GTest::gtest_main hip_model)
target_include_directories(test_hipctl_model PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_hipctl_model PRIVATE HIPCTL_PATH="$<TARGET_FILE:hipctl>"
                           HIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_hipctl_model hipctl)
gtest_discover_tests(test_hipctl_model TEST_PREFIX "host_tools." DISCOVERY_TIMEOUT 60)

add_executable(test_host_protocol test_host_protocol.cpp)
hip_target(test_host_protocol)
target_link_libraries(test_host_protocol PRIVATE GTest::gtest_main hip_host_protocol)
target_include_directories(test_host_protocol PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_host_protocol PRIVATE HIPCTL_PATH="$<TARGET_FILE:hipctl>"
                           HIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_host_protocol hipctl)
gtest_discover_tests(test_host_protocol TEST_PREFIX "host_tools." DISCOVERY_TIMEOUT 60)
