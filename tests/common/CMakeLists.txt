# tests/common: pieces shared by several test areas. An OBJECT library, so the replacement
# operator new is always linked in (a static archive member might not be pulled).
add_library(hip_test_allocation_counter OBJECT allocation_counter.cpp)
target_include_directories(hip_test_allocation_counter PUBLIC ${PROJECT_SOURCE_DIR})
hip_target(hip_test_allocation_counter)
