# firmware/canopen: the controller's CiA 301/402 master; protocol constants shared with sim/epos.
add_library(hip_canopen_protocol INTERFACE)
target_include_directories(hip_canopen_protocol INTERFACE ${PROJECT_SOURCE_DIR})
target_compile_features(hip_canopen_protocol INTERFACE cxx_std_20)
