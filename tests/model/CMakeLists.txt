# tests/model: kinematics, Jacobians, dynamics, parameters, TOML loader and workspace of the
# mechanism model (firmware/model). All fast; run with ctest -R '^model\.'.
add_executable(model_tests
  test_kinematics.cpp
  test_jacobian.cpp
  test_dynamics.cpp
  test_dynamics_model.cpp
  test_body_frames.cpp
  test_params_toml.cpp
  test_param_record.cpp
  test_gain_params.cpp
  test_homing_parameters.cpp
  test_sizing.cpp
  test_trig.cpp
  test_orientation_error.cpp
  test_workspace.cpp)
hip_target(model_tests)
target_link_libraries(model_tests PRIVATE hip_model hip_model_toml GTest::gtest_main)
target_compile_definitions(model_tests PRIVATE HIP_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
hip_unit_tests(model_tests TEST_PREFIX model. DISCOVERY_TIMEOUT 60)

# Its own executable: EIGEN_RUNTIME_NO_MALLOC changes Eigen's inline allocators, and sharing
# instantiations with other translation units could link the unguarded ones.
add_executable(model_no_heap_tests test_no_heap.cpp)
hip_target(model_no_heap_tests)
target_link_libraries(model_no_heap_tests PRIVATE hip_model GTest::gtest_main)
hip_unit_tests(model_no_heap_tests TEST_PREFIX model. DISCOVERY_TIMEOUT 60)

# The float model must build for the Cortex-M4F (single-precision FPU, no exceptions). Syntax
# only (templates are still instantiated and warned about): code generation adds nothing here.
find_program(HIP_ARM_GXX arm-none-eabi-g++)
if(HIP_ARM_GXX)
  get_target_property(_hip_eigen_inc Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
  add_test(NAME model.compiles_for_cortex_m4f
           COMMAND ${HIP_ARM_GXX} -std=c++20 -fsyntax-only -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16
                   -mfloat-abi=hard -fno-exceptions -fno-rtti -Wall -Wextra -Wpedantic -Werror
                   -Wdouble-promotion -I${PROJECT_SOURCE_DIR} -isystem ${_hip_eigen_inc}
                   ${CMAKE_CURRENT_SOURCE_DIR}/mcu_probe.cpp)
endif()
