# firmware/app: the application around the control core: host protocol, cycle orchestration.
add_library(hip_host_protocol STATIC host_protocol.cpp)
hip_target(hip_host_protocol)
target_include_directories(hip_host_protocol PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hip_host_protocol PUBLIC hip_hal)
target_compile_features(hip_host_protocol PUBLIC cxx_std_20)
