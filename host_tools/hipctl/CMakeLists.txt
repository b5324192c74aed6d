# hipctl: the bench tool. One file per group of subcommands; main.cpp only wires them up.
add_executable(hipctl
  main.cpp
  busload_command.cpp
  can_commands.cpp
  model_commands.cpp
  model_io.cpp
  report_command.cpp
  dbc_command.cpp
  workspace_command.cpp
  motor_sizing.cpp
  size_command.cpp
  trajectory_file.cpp
  sdo_session.cpp
  sdo_value.cpp
  sdo_commands.cpp
  drive_parameter_set.cpp
  bus_owner.cpp
  config_commands.cpp
  frame_decoder.cpp
  dump_command.cpp
  controller_status.cpp
  record_command.cpp
  capture_command.cpp
  capture_client.cpp
  plot_command.cpp
  host_client.cpp
  status_command.cpp
  drive_commands.cpp
  motion_commands.cpp
  home_command.cpp
  jog_command.cpp
  jog_tui.cpp
  raw_terminal.cpp
  commission_command.cpp
  params_command.cpp
  identify_command.cpp
  identify_rig.cpp
  rig_run_alignment.cpp
  gains_command.cpp
  step_command.cpp
)
hip_target(hipctl)
target_link_libraries(hipctl PRIVATE CLI11::CLI11 fmt::fmt hip_hal)
target_compile_definitions(hipctl PRIVATE HIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}" HIP_PYTHON="${HIP_PYTHON}")
target_include_directories(hipctl PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(hipctl PRIVATE hip_model hip_model_toml hip_host_protocol)
target_link_libraries(hipctl PRIVATE hip_canopen hip_app hip_identify)
target_link_libraries(hipctl PRIVATE hip_hal_linux hip_hal_text)
