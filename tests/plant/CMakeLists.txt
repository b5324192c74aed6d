# tests/plant: the simulated hip joint (sim/plant): Simbody mechanism against an exact reference,
# DC motor against the analytic solution, encoder, coupling, the links' stops and the encoder index. Run with ctest -R '^plant\.'
# (about 30 s); the benchmark with ctest -L bench -R plant or build-*/tests/plant/bench_plant 5.
if(NOT TARGET hip_plant)
  return()
endif()
add_executable(plant_tests
  test_plant_dynamics.cpp
  test_plant_motor.cpp
  test_plant_coupling.cpp
  test_plant_body_frames.cpp
  test_plant_stops.cpp
  test_plant_brake.cpp)
hip_target(plant_tests)
target_link_libraries(plant_tests PRIVATE hip_plant hip_model GTest::gtest_main)
gtest_discover_tests(plant_tests TEST_PREFIX plant. DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

add_executable(bench_plant bench_plant.cpp)
hip_target(bench_plant)
target_link_libraries(bench_plant PRIVATE hip_plant hip_model)
# Short form: a tenth of a simulated second, so it stays built and runnable without costing time.
add_test(NAME plant.bench_plant COMMAND bench_plant 0.1)
set_tests_properties(plant.bench_plant PROPERTIES LABELS bench)
