# tests/runner: the lockstep runner and hip-sim: closed-loop tracking, determinism, watchdog,
# supervisor faults end to end, sign conventions, and the runner benchmark.
add_executable(test_runner test_closed_loop.cpp test_lockstep.cpp test_faults.cpp)
hip_target(test_runner)
target_link_libraries(test_runner PRIVATE hip_sim_runner GTest::gtest_main)
gtest_discover_tests(test_runner DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

add_executable(bench_runner bench_runner.cpp)
hip_target(bench_runner)
target_link_libraries(bench_runner PRIVATE hip_sim_runner)
add_test(NAME runner_bench COMMAND bench_runner --seconds 0.5)
set_tests_properties(runner_bench PROPERTIES LABELS bench)
