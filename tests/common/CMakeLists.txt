# tests/common: pieces shared by several test areas. An OBJECT library, so the replacement
# allocator is always linked in (a static archive member might not be pulled).
add_library(hip_test_allocation_counter OBJECT allocation_counter.cpp)
target_include_directories(hip_test_allocation_counter PUBLIC ${PROJECT_SOURCE_DIR})
hip_target(hip_test_allocation_counter)

add_executable(test_allocation_counter test_allocation_counter.cpp)
target_link_libraries(test_allocation_counter PRIVATE hip_test_allocation_counter GTest::gtest_main)
hip_target(test_allocation_counter)
hip_unit_tests(test_allocation_counter TEST_PREFIX "common." DISCOVERY_TIMEOUT 60)
