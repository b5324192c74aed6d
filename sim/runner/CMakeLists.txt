# sim/runner: the lockstep co-simulation (library hip_sim_runner) and the `hip-sim` executable
# (lockstep closed-loop runs, and the real-time simulator of the three drives and the plant).
# hip_sim_lockstep is the one lockstep loop alone (drives, bus, arbitration, bare rotors), without
# the plant: the node's and the master's tests link it without Simbody.
add_library(hip_sim_lockstep STATIC lockstep_harness.cpp)
hip_target(hip_sim_lockstep)
target_link_libraries(hip_sim_lockstep PUBLIC hip_sim_bus hip_epos hip_canopen hip_hal_virtual)

add_library(hip_sim_runner STATIC
  lockstep_host.cpp
  lockstep_runner.cpp
  plant_mechanism.cpp
  sync_exchange.cpp
  load_tuned_gains.cpp
  telemetry_log.cpp
  paper_run.cpp
  fault_scenario.cpp
  scenario_reboot.cpp
  scenario_master_loss.cpp
  scenarios.cpp
  identify_run.cpp
  homing_run.cpp
  step_response.cpp
  plot.cpp)
hip_target(hip_sim_runner)
target_link_libraries(hip_sim_runner PUBLIC hip_sim_lockstep hip_identify hip_app hip_sim_bus hip_plant hip_epos hip_canopen hip_control hip_hal_virtual
                                            hip_hal_text fmt::fmt)
target_compile_definitions(hip_sim_runner PRIVATE HIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                  HIP_PYTHON="${HIP_PYTHON}")

if(TARGET hip_hal_linux)
  add_library(hip_sim_realtime STATIC realtime_sim.cpp lockstep_log_streams.cpp)
  hip_target(hip_sim_realtime)
  target_link_libraries(hip_sim_realtime PUBLIC hip_sim_runner hip_hal_linux)
  add_executable(hip-sim hip_sim_main.cpp identify_command.cpp)
  hip_target(hip-sim)
  target_link_libraries(hip-sim PRIVATE hip_sim_realtime hip_model_toml CLI11::CLI11 fmt::fmt)
endif()
