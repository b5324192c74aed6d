# tests/host_tools: hipctl run as a user runs it (exit codes, printed output, files written).
add_executable(test_hipctl_model test_hipctl_model.cpp)
hip_target(test_hipctl_model)
target_link_libraries(test_hipctl_model PRIVATE GTest::gtest_main hip_model)
target_include_directories(test_hipctl_model PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_hipctl_model PRIVATE HIPCTL_PATH="$<TARGET_FILE:hipctl>"
                           HIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_hipctl_model hipctl)
gtest_discover_tests(test_hipctl_model TEST_PREFIX "host_tools." DISCOVERY_TIMEOUT 60)

add_executable(test_host_protocol test_host_protocol.cpp)
hip_target(test_host_protocol)
target_link_libraries(test_host_protocol PRIVATE GTest::gtest_main hip_host_protocol hip_control)
target_include_directories(test_host_protocol PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_host_protocol PRIVATE HIPCTL_PATH="$<TARGET_FILE:hipctl>"
                           HIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_host_protocol hipctl)
gtest_discover_tests(test_host_protocol TEST_PREFIX "host_tools." DISCOVERY_TIMEOUT 60)

# The committed DBC through a strict parser: every stated range encodable, value tables equal to
# the firmware's mode, fault, command and refusal names.
add_test(NAME host_tools.dbc_ranges_and_value_tables
         COMMAND ${HIP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_dbc.py
                 ${PROJECT_SOURCE_DIR}/host_tools/dbc/hipjoint.dbc ${PROJECT_SOURCE_DIR})
set_tests_properties(host_tools.dbc_ranges_and_value_tables PROPERTIES LABELS python)

# hipctl at the bench (two processes over the software bus, in a network namespace of their own
# through the hal engineer's wrapper): sdo / config / dump against epos-sim; dump / record / plot
# with a stand-in controller (frames from `hipctl can send`) and the controller commands' bad input.
set(HIPCTL_NETNS ${PROJECT_SOURCE_DIR}/tests/hal/run_in_netns.sh)
if(TARGET hipctl AND TARGET epos-sim)
  add_test(NAME host_tools.hipctl_bench_sdo
           COMMAND ${HIPCTL_NETNS} ${CMAKE_CURRENT_SOURCE_DIR}/test_hipctl_bench_sdo.sh
                   $<TARGET_FILE:hipctl> $<TARGET_FILE:epos-sim>)
  set_tests_properties(host_tools.hipctl_bench_sdo PROPERTIES TIMEOUT 120)
endif()
# hipctl commission against drives wired wrong in each way, a correct one, --store through 1010
# into epos-sim's --store file, and a corrupt store file.
if(TARGET hipctl AND TARGET epos-sim)
  add_test(NAME host_tools.hipctl_commission
           COMMAND ${HIPCTL_NETNS} ${CMAKE_CURRENT_SOURCE_DIR}/test_hipctl_commission.sh
                   $<TARGET_FILE:hipctl> $<TARGET_FILE:epos-sim>)
  set_tests_properties(host_tools.hipctl_commission PROPERTIES TIMEOUT 120)
endif()
if(TARGET hipctl)
  add_test(NAME host_tools.hipctl_bench_record
           COMMAND ${HIPCTL_NETNS} ${CMAKE_CURRENT_SOURCE_DIR}/test_hipctl_bench_record.sh
                   $<TARGET_FILE:hipctl> ${HIP_PYTHON})
  set_tests_properties(host_tools.hipctl_bench_record PROPERTIES TIMEOUT 120 LABELS python)
endif()
# Against the controller firmware and hip-sim (drives + Simbody plant in real time): status, the
# live monitor, estop / enable refused / reset round trips, jog, move, run FILE, record. A fault at
# start-up fails with both processes' logs (bench_up.sh). Run serially: two real-time processes
# beside a parallel test measure the machine, not the tools.
if(TARGET hipctl AND TARGET hip-sim AND TARGET hip-firmware)
  add_test(NAME host_tools.hipctl_bench_firmware
           COMMAND ${HIPCTL_NETNS} ${CMAKE_CURRENT_SOURCE_DIR}/test_hipctl_bench_firmware.sh
                   $<TARGET_FILE:hipctl> $<TARGET_FILE:hip-firmware> $<TARGET_FILE:hip-sim>)
  set_tests_properties(host_tools.hipctl_bench_firmware PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE)
endif()
# hipctl capture: every cycle of a move at 1 kHz, recorded in the controller and fetched after.
if(TARGET hipctl AND TARGET hip-sim AND TARGET hip-firmware)
  add_test(NAME host_tools.hipctl_capture
           COMMAND ${HIPCTL_NETNS} ${CMAKE_CURRENT_SOURCE_DIR}/test_hipctl_capture.sh
                   $<TARGET_FILE:hipctl> $<TARGET_FILE:hip-firmware> $<TARGET_FILE:hip-sim> ${HIP_PYTHON})
  set_tests_properties(host_tools.hipctl_capture PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE LABELS "realtime;python")
endif()
# The controller process frozen for 100 ms six times during the paper trajectory, under the bench's
# lengthened watches: no fault (the step after a freeze integrates the time that passed).
if(TARGET hipctl AND TARGET hip-sim AND TARGET hip-firmware)
  add_test(NAME host_tools.hipctl_bench_freeze
           COMMAND ${HIPCTL_NETNS} ${CMAKE_CURRENT_SOURCE_DIR}/test_hipctl_bench_freeze.sh
                   $<TARGET_FILE:hipctl> $<TARGET_FILE:hip-firmware> $<TARGET_FILE:hip-sim>)
  set_tests_properties(host_tools.hipctl_bench_freeze PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE LABELS "realtime")
endif()
# hipctl identify --bus on hip-sim in real time. Default form: the commanded torques of one run
# of 2 periods of 2 s, 2 harmonics (condition 3435.9; residual measured 2.4-3.1 % of peak, bound
# 3.5), then the validation run (3.96-5.28 %, bound 6.0), 75 s. Long forms: 6 s, 5 harmonics, 1
# period (condition 97.2; 1.91-1.96 %, bound 2.3; validation 3.52-3.57 %, bound 4.2; 105 s); and the drives' actual torques (the torque probe, three runs with a
# disable between, on a plant and a controller with holding brakes: 3.26 %, bound 4.0), labelled
# long for its 190 s (three fetches of 5,500 samples).
if(TARGET hipctl AND TARGET hip-sim AND TARGET hip-firmware)
  set(identify_rig ${HIPCTL_NETNS} ${CMAKE_CURRENT_SOURCE_DIR}/test_hipctl_identify_rig.sh
      $<TARGET_FILE:hipctl> $<TARGET_FILE:hip-firmware> $<TARGET_FILE:hip-sim> ${HIP_PYTHON})
  add_test(NAME host_tools.hipctl_identify_rig COMMAND ${identify_rig} commanded 2 2 2 3.5 3435.9 6.0)
  set_tests_properties(host_tools.hipctl_identify_rig PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE LABELS "realtime;python")
  add_test(NAME host_tools.hipctl_identify_rig_long COMMAND ${identify_rig} commanded 6 1 5 2.3 97.2 4.2)
  set_tests_properties(host_tools.hipctl_identify_rig_long PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE LABELS "realtime;python;long")
  add_test(NAME host_tools.hipctl_identify_rig_actual COMMAND ${identify_rig} actual 2 2 2 4.0 3435.9)
  set_tests_properties(host_tools.hipctl_identify_rig_actual PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE LABELS "realtime;python;long")
endif()
# hipctl step: one motor's step response over the bus (the capture of every cycle), against the
# lockstep step response of the same step.
if(TARGET hipctl AND TARGET hip-sim AND TARGET hip-firmware)
  add_test(NAME host_tools.hipctl_step
           COMMAND ${HIPCTL_NETNS} ${CMAKE_CURRENT_SOURCE_DIR}/test_hipctl_step.sh
                   $<TARGET_FILE:hipctl> $<TARGET_FILE:hip-firmware> $<TARGET_FILE:hip-sim> ${HIP_PYTHON})
  # A bench attempt that fails during a proven scheduler stall is repeated (test_hipctl_step.sh).
  set_tests_properties(host_tools.hipctl_step PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE LABELS "realtime;python")
endif()
# hipctl home against hip-firmware (its default with incremental encoders: homing_required) and
# hip-sim --unknown-start (the plant powers up at a pose the controller does not know): refused
# enable, homing with the configured method, the pose against the plant's, a move, homing again
# with --method stop-negative-index. A step that fails during a proven scheduler stall of this VM
# is repeated (test_hipctl_home.sh says how it is proven). The default suite's short form homes
# once with the fastest search (homing_short.toml) and checks the pose against its bound from the
# mechanism; the full forms (every step, homing_fast.toml; and the parameter file's default
# speeds) are labelled long: on this VM under load, stalls of 100 ms came every 10-20 s, and
# their longer runs meet more of them.
if(TARGET hipctl AND TARGET hip-sim AND TARGET hip-firmware)
  add_test(NAME host_tools.hipctl_home
           COMMAND ${HIPCTL_NETNS} ${CMAKE_CURRENT_SOURCE_DIR}/test_hipctl_home.sh
                   $<TARGET_FILE:hipctl> $<TARGET_FILE:hip-firmware> $<TARGET_FILE:hip-sim>
                   ${CMAKE_CURRENT_SOURCE_DIR}/homing_short.toml short)
  set_tests_properties(host_tools.hipctl_home PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE LABELS "realtime")
  add_test(NAME host_tools.hipctl_home_full
           COMMAND ${HIPCTL_NETNS} ${CMAKE_CURRENT_SOURCE_DIR}/test_hipctl_home.sh
                   $<TARGET_FILE:hipctl> $<TARGET_FILE:hip-firmware> $<TARGET_FILE:hip-sim>
                   ${CMAKE_CURRENT_SOURCE_DIR}/homing_fast.toml)
  set_tests_properties(host_tools.hipctl_home_full PROPERTIES TIMEOUT 240 RUN_SERIAL TRUE LABELS "realtime;long")
  add_test(NAME host_tools.hipctl_home_long
           COMMAND ${HIPCTL_NETNS} ${CMAKE_CURRENT_SOURCE_DIR}/test_hipctl_home.sh
                   $<TARGET_FILE:hipctl> $<TARGET_FILE:hip-firmware> $<TARGET_FILE:hip-sim>)
  set_tests_properties(host_tools.hipctl_home_long PROPERTIES TIMEOUT 400 RUN_SERIAL TRUE LABELS "realtime;long")
endif()
# A drive that reboots (NMT reset node), a controller that stops answering (SIGSTOP: move, record
# and jog end with "stopped answering"), and a firmware killed and started again, against
# hip-sim with the leg payload (its gearhead holds the unpowered joint while the master is gone).
if(TARGET hipctl AND TARGET hip-sim AND TARGET hip-firmware)
  add_test(NAME host_tools.hipctl_bench_restart
           COMMAND ${HIPCTL_NETNS} ${CMAKE_CURRENT_SOURCE_DIR}/test_hipctl_bench_restart.sh
                   $<TARGET_FILE:hipctl> $<TARGET_FILE:hip-firmware> $<TARGET_FILE:hip-sim>
                   ${PROJECT_SOURCE_DIR}/config/leg_payload.toml)
  set_tests_properties(host_tools.hipctl_bench_restart PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE LABELS realtime)
endif()

# The parameter record: hipctl params upload / read / erase against hip-firmware --param-store,
# the next start's boot line, a corrupted store refused at boot.
if(TARGET hipctl AND TARGET hip-firmware)
  add_test(NAME host_tools.hipctl_params
           COMMAND ${HIPCTL_NETNS} ${CMAKE_CURRENT_SOURCE_DIR}/test_hipctl_params.sh
                   $<TARGET_FILE:hipctl> $<TARGET_FILE:hip-firmware> ${PROJECT_SOURCE_DIR})
  set_tests_properties(host_tools.hipctl_params PROPERTIES TIMEOUT 180)
endif()
# Two operators at once (a stale jog stream across another client's estop -> reset -> enable),
# the drives' real states in status, and a reset whose fault latches again at once.
if(TARGET hipctl AND TARGET hip-sim AND TARGET hip-firmware)
  add_test(NAME host_tools.hipctl_operators
           COMMAND ${HIPCTL_NETNS} ${CMAKE_CURRENT_SOURCE_DIR}/test_hipctl_operators.sh
                   $<TARGET_FILE:hipctl> $<TARGET_FILE:hip-firmware> $<TARGET_FILE:hip-sim>)
  set_tests_properties(host_tools.hipctl_operators PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE)
endif()
# hip-firmware's exit code: 3 for a run that ended with a latched fault, 0 once the fault was reset.
if(TARGET hipctl AND TARGET hip-sim AND TARGET hip-firmware)
  add_test(NAME host_tools.firmware_fault_exit
           COMMAND ${HIPCTL_NETNS} ${CMAKE_CURRENT_SOURCE_DIR}/test_firmware_fault_exit.sh
                   $<TARGET_FILE:hipctl> $<TARGET_FILE:hip-firmware> $<TARGET_FILE:hip-sim>)
  set_tests_properties(host_tools.firmware_fault_exit PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE)
endif()
if(TARGET hipctl AND TARGET hip-firmware)
  add_test(NAME host_tools.hipctl_gains
           COMMAND ${HIPCTL_NETNS} ${CMAKE_CURRENT_SOURCE_DIR}/test_hipctl_gains.sh
                   $<TARGET_FILE:hipctl> $<TARGET_FILE:hip-firmware>)
  set_tests_properties(host_tools.hipctl_gains PROPERTIES TIMEOUT 180)
endif()
# The interactive jog UI through tmux against the controller firmware (fails, naming it, when tmux
# is missing or the controller faults at start-up).
if(TARGET hipctl AND TARGET hip-sim AND TARGET hip-firmware)
  add_test(NAME host_tools.hipctl_jog_tui
           COMMAND ${HIPCTL_NETNS} ${CMAKE_CURRENT_SOURCE_DIR}/test_hipctl_jog_tui.sh
                   $<TARGET_FILE:hipctl> $<TARGET_FILE:hip-firmware> $<TARGET_FILE:hip-sim>)
  set_tests_properties(host_tools.hipctl_jog_tui PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE)
endif()

# Bad input to hipctl, hip-sim, hip-firmware and epos-sim, table-driven: exit 2, one line, no hang (20 s
# per call), nothing left behind.
if(TARGET hipctl AND TARGET hip-sim AND TARGET hip-firmware AND TARGET epos-sim)
  add_test(NAME host_tools.bad_input
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_bad_input.sh $<TARGET_FILE:hipctl> $<TARGET_FILE:hip-sim>
                   $<TARGET_FILE:hip-firmware> $<TARGET_FILE:epos-sim>)
  set_tests_properties(host_tools.bad_input PROPERTIES TIMEOUT 300)
endif()

# hipctl's request/reply client against the controller's frame gate (a seq collision with an
# earlier hipctl is sent again with the next seq).
add_executable(test_host_client test_host_client.cpp ${PROJECT_SOURCE_DIR}/host_tools/hipctl/host_client.cpp
  ${PROJECT_SOURCE_DIR}/host_tools/hipctl/controller_status.cpp)
hip_target(test_host_client)
target_link_libraries(test_host_client PRIVATE GTest::gtest_main fmt::fmt hip_host_protocol hip_control hip_hal hip_hal_linux)
target_include_directories(test_host_client PRIVATE ${PROJECT_SOURCE_DIR})
gtest_discover_tests(test_host_client TEST_PREFIX "host_tools." DISCOVERY_TIMEOUT 60)

add_executable(test_capture_client test_capture_client.cpp
  ${PROJECT_SOURCE_DIR}/host_tools/hipctl/capture_client.cpp
  ${PROJECT_SOURCE_DIR}/host_tools/hipctl/host_client.cpp
  ${PROJECT_SOURCE_DIR}/host_tools/hipctl/controller_status.cpp)
hip_target(test_capture_client)
target_link_libraries(test_capture_client PRIVATE GTest::gtest_main fmt::fmt hip_host_protocol hip_app hip_control hip_hal hip_hal_linux)
target_include_directories(test_capture_client PRIVATE ${PROJECT_SOURCE_DIR})
gtest_discover_tests(test_capture_client TEST_PREFIX "host_tools." DISCOVERY_TIMEOUT 60)

# hipctl identify --bus: from a capture to the recording the fit takes (cycle grid, excitation
# found by its plan, runs aligned), without a bus.
add_executable(test_rig_run_alignment test_rig_run_alignment.cpp
  ${PROJECT_SOURCE_DIR}/host_tools/hipctl/rig_run_alignment.cpp)
hip_target(test_rig_run_alignment)
target_link_libraries(test_rig_run_alignment PRIVATE GTest::gtest_main fmt::fmt hip_identify)
target_include_directories(test_rig_run_alignment PRIVATE ${PROJECT_SOURCE_DIR})
hip_unit_tests(test_rig_run_alignment TEST_PREFIX "host_tools." DISCOVERY_TIMEOUT 60)
