# hipjoint: controller firmware and host simulator for a 3-RRR spherical parallel hip joint.
# Top level: options, dependencies, and the layers in their one allowed direction
# (host_tools, sim -> firmware -> hal). See README.md for the two commands users type.
cmake_minimum_required(VERSION 3.25)
project(hipjoint VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(HIP_BUILD_SIM "Build the simulator (EPOS4 emulator, plant, runners)" ON)
option(HIP_BUILD_HOST_TOOLS "Build hipctl and the host tools" ON)
option(HIP_BUILD_TESTS "Build the tests and benchmarks" ON)
option(HIP_SANITIZE "Build with AddressSanitizer and UBSan" OFF)

# Cross builds for the MCU (cmake/arm-none-eabi.cmake) only build the firmware core and port.
if(CMAKE_CROSSCOMPILING)
  set(HIP_BUILD_SIM OFF)
  set(HIP_BUILD_HOST_TOOLS OFF)
  set(HIP_BUILD_TESTS OFF)
  # GCC turns the zeroing of the model's fixed-size results (Eigen's Zero() of each 3x3) into
  # memset calls, about 40 instructions each for 36 bytes and a dozen of them every cycle; the
  # stores in line cost a fraction of that.
  add_compile_options(-fno-tree-loop-distribute-patterns)
endif()

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(HipWarnings)
include(HipDependencies)

if(HIP_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(hal)
add_subdirectory(firmware)
if(HIP_BUILD_SIM)
  add_subdirectory(sim)
endif()
if(HIP_BUILD_HOST_TOOLS)
  add_subdirectory(host_tools)
endif()
if(HIP_BUILD_TESTS)
  add_subdirectory(tests)
endif()
