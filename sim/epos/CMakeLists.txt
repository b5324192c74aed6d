# sim/epos: the EPOS4 drive emulator (library hip_epos) and the stand-alone `epos-sim`.
# Uses the shared protocol constants of firmware/canopen (hip_canopen_protocol), never the master.
add_library(hip_epos
  object_dictionary.cpp
  od_table.cpp
  sdo_server.cpp
  pdo_engine.cpp
  error_manager.cpp
  power_state_machine.cpp
  trapezoidal_profile.cpp
  profile_position_setpoints.cpp
  motion_cascade.cpp
  homing_mode.cpp
  epos4_drive.cpp
  simple_motor.cpp
  eds_writer.cpp
  parameter_store.cpp
)
hip_target(hip_epos)
target_link_libraries(hip_epos PUBLIC hip_hal hip_canopen_protocol PRIVATE fmt::fmt hip_hal_linux)

if(TARGET hip_hal_linux)
  add_executable(epos-sim epos_sim_main.cpp)
  hip_target(epos-sim)
  target_link_libraries(epos-sim PRIVATE hip_epos hip_hal_linux CLI11::CLI11 fmt::fmt)
endif()
