# hal: CAN bus interface, clocks and tickers, and their backends. Uses nothing of ours.
add_library(hip_hal INTERFACE)
target_include_directories(hip_hal INTERFACE ${PROJECT_SOURCE_DIR})
target_compile_features(hip_hal INTERFACE cxx_std_20)

# In-process bus: standard C++ only, builds everywhere.
add_subdirectory(virtual)

# candump/cansend text (host tools, simulator and recorder logs).
if(NOT CMAKE_CROSSCOMPILING)
  add_library(hip_hal_text can_text.cpp)
  hip_target(hip_hal_text)
  target_link_libraries(hip_hal_text PUBLIC hip_hal)
endif()

# Linux backends and open_bus().
if(CMAKE_SYSTEM_NAME STREQUAL "Linux" AND NOT CMAKE_CROSSCOMPILING)
  add_subdirectory(linux)
endif()
