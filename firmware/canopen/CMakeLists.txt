# firmware/canopen: the controller's CiA 301/402 master; protocol constants shared with sim/epos.
add_library(hip_canopen_protocol INTERFACE)
target_include_directories(hip_canopen_protocol INTERFACE ${PROJECT_SOURCE_DIR})
target_compile_features(hip_canopen_protocol INTERFACE cxx_std_20)

# The master: NMT, SYNC, SDO client, drive configuration, PDO codec, CiA 402 drive proxy,
# heartbeat/EMCY, unit conversion, bus load, and the CanopenMaster facade. Firmware rules:
# no exceptions (enforced here), no heap, no I/O.
add_library(hip_canopen
  bus_load.cpp
  canopen_master.cpp
  cia402_drive.cpp
  drive_config.cpp
  pdo_codec.cpp
  sdo_client.cpp
)
hip_target(hip_canopen)
target_compile_options(hip_canopen PRIVATE -fno-exceptions)
target_link_libraries(hip_canopen PUBLIC hip_hal hip_canopen_protocol)
# The MCU build: the master's per-cycle conversions in float (real.hpp). PUBLIC: every user of the
# master must see the same types.
if(CMAKE_CROSSCOMPILING)
  target_compile_definitions(hip_canopen PUBLIC HIP_CANOPEN_REAL_FLOAT)
endif()
