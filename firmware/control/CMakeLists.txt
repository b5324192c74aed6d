# firmware/control: the pure control core (trajectories, PID, supervisor, mode machine, timing,
# telemetry ring, the Controller step). Header-only templates on the scalar like the model;
# the library's one source explicitly instantiates them for float (the MCU) and double (host)
# so both compile under our warnings on every build.
add_library(hip_control STATIC instantiate.cpp)
target_include_directories(hip_control PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hip_control PUBLIC hip_model Eigen3::Eigen)
target_compile_features(hip_control PUBLIC cxx_std_20)
hip_target(hip_control)
