# firmware/port/linux: `hip-firmware`, the firmware core (hip_app) on a Linux real-time thread.
# A host program: CLI11 and the TOML loader are fine here; the core it calls stays heap-free.
if(NOT TARGET hip_hal_linux)
  return()
endif()
find_package(Threads REQUIRED)
add_executable(hip-firmware main.cpp rt_setup.cpp file_param_storage.cpp)
hip_target(hip-firmware)
target_link_libraries(hip-firmware PRIVATE hip_app hip_hal_linux hip_model_toml CLI11::CLI11 Threads::Threads)
