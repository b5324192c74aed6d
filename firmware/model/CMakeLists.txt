# firmware/model: kinematics, dynamics, parameters, workspace (header-only templates on the
# scalar type so the MCU build instantiates them with float).
add_library(hip_model INTERFACE)
target_include_directories(hip_model INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(hip_model INTERFACE Eigen3::Eigen)
target_compile_features(hip_model INTERFACE cxx_std_20)

# Host-only: the TOML parameter loader (toml++). The firmware core never links this.
if(NOT CMAKE_CROSSCOMPILING)
  add_library(hip_model_toml STATIC params_toml.cpp)
  hip_target(hip_model_toml)
  target_link_libraries(hip_model_toml PUBLIC hip_model PRIVATE tomlplusplus::tomlplusplus hip_hal_linux)
endif()
