# hal/virtual: the in-process virtual bus (lockstep simulation, deterministic tests). Standard
# C++ only, no OS API, so it builds for the host and the MCU alike; virtual_registry.cpp (named
# buses shared within a process) uses std::mutex and is host-only.
add_library(hip_hal_virtual
  fault_injection.cpp
  virtual_bus.cpp
)
if(NOT CMAKE_CROSSCOMPILING)
  target_sources(hip_hal_virtual PRIVATE virtual_registry.cpp)
endif()
hip_target(hip_hal_virtual)
target_link_libraries(hip_hal_virtual PUBLIC hip_hal)
