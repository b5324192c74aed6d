# firmware/model: kinematics, dynamics, parameters, workspace (header-only templates on the
# scalar type so the MCU build instantiates them with float).
add_library(hip_model INTERFACE)
target_include_directories(hip_model INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(hip_model INTERFACE Eigen3::Eigen)
target_compile_features(hip_model INTERFACE cxx_std_20)
