# tests/identify: the identification library on the model (unit), and its benchmark.
add_executable(test_identify test_identify.cpp test_band_limit.cpp)
hip_target(test_identify)
target_link_libraries(test_identify PRIVATE hip_identify hip_model_toml GTest::gtest_main)
hip_unit_tests(test_identify TEST_PREFIX "identify.")

add_executable(bench_identify bench_identify.cpp)
hip_target(bench_identify)
target_link_libraries(bench_identify PRIVATE hip_identify)
add_test(NAME identify.bench COMMAND bench_identify --repeat 1)
set_tests_properties(identify.bench PROPERTIES LABELS bench)
