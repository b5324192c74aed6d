# firmware/app: the application around the control core: host protocol, cycle orchestration.
add_library(hip_host_protocol STATIC host_protocol.cpp)
hip_target(hip_host_protocol)
target_include_directories(hip_host_protocol PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hip_host_protocol PUBLIC hip_hal)
target_compile_features(hip_host_protocol PUBLIC cxx_std_20)

# The controller node: CANopen master + control core + host server + telemetry in the 1 kHz
# cycle. Firmware rules: no exceptions (enforced here), no heap after construction, no I/O.
add_library(hip_app STATIC controller_node.cpp host_server.cpp param_service.cpp capture_service.cpp param_store.cpp param_commit.cpp homing_sequence.cpp)
hip_target(hip_app)
target_compile_options(hip_app PRIVATE -fno-exceptions)
target_link_libraries(hip_app PUBLIC hip_host_protocol hip_canopen hip_control hip_hal)
# The MCU build: the scalar of the node's control data is float (real.hpp) and the telemetry ring
# is small (controller_node.hpp). PUBLIC: every user of the node must see the same types.
if(CMAKE_CROSSCOMPILING)
  target_compile_definitions(hip_app PUBLIC HIP_APP_REAL_FLOAT HIP_APP_SMALL_RAM)
endif()
