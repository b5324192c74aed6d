# Dependency discovery. Every dependency is a Debian 12 package, installed by scripts/setup.
# The MCU cross build needs only Eigen (header-only, found by path).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)

if(CMAKE_CROSSCOMPILING)
  return()
endif()

find_package(Threads REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
# Debian 12's msgpack-cxx 4.1 installs its config as 'msgpack' (target msgpackc-cxx).
find_package(msgpack REQUIRED CONFIG NAMES msgpack msgpack-cxx)

# toml++ ships a CMake config in Debian 12 (tomlplusplus::tomlplusplus); fall back to pkg-config.
find_package(tomlplusplus QUIET)
if(NOT TARGET tomlplusplus::tomlplusplus)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
  add_library(tomlplusplus::tomlplusplus ALIAS PkgConfig::TOMLPP)
endif()

if(HIP_BUILD_TESTS)
  find_package(GTest REQUIRED)
  find_package(benchmark REQUIRED)
endif()

if(HIP_BUILD_SIM OR HIP_BUILD_TESTS)
  # Debian's mujocoTargets.cmake (2.2.2) names /usr/include/libqhull_r/ as an include directory
  # of mujoco::mujoco, but libmujoco-dev does not install it and CMake rejects imported targets
  # whose include directories are missing. Rather than patch the system, we skip that config and
  # make our own target from the installed header and library (MuJoCo's public API needs no qhull
  # headers).
  find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h)
  find_library(MUJOCO_LIBRARY mujoco)
  if(MUJOCO_INCLUDE_DIR AND MUJOCO_LIBRARY)
    add_library(hip_mujoco INTERFACE)
    target_include_directories(hip_mujoco SYSTEM INTERFACE ${MUJOCO_INCLUDE_DIR})
    target_link_libraries(hip_mujoco INTERFACE ${MUJOCO_LIBRARY})
    set(HIP_HAVE_MUJOCO ON)
  else()
    message(FATAL_ERROR "MuJoCo not found: run scripts/setup (package libmujoco-dev)")
  endif()
  find_package(Simbody QUIET)
  if(Simbody_FOUND)
    set(HIP_HAVE_SIMBODY ON)
  endif()
endif()

# Debian's python3 with python3-can/numpy/matplotlib; a pyenv python on PATH would not see them.
find_program(HIP_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT HIP_PYTHON)
  find_program(HIP_PYTHON NAMES python3 REQUIRED)
endif()
