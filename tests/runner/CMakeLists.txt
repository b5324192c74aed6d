# tests/runner: the lockstep runner and hip-sim: closed-loop tracking, determinism, watchdog,
# supervisor faults end to end, sign conventions, and the runner benchmark.
add_executable(test_runner test_closed_loop.cpp test_lockstep.cpp test_faults.cpp test_scenarios.cpp test_reboot.cpp
                           test_master_loss.cpp test_homing.cpp test_homing_faults.cpp test_unpowered_fall.cpp)
hip_target(test_runner)
target_link_libraries(test_runner PRIVATE hip_sim_runner GTest::gtest_main)
target_compile_definitions(test_runner PRIVATE HIP_BASELINE_DIR="${PROJECT_SOURCE_DIR}/tests/baselines")
gtest_discover_tests(test_runner DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# A lockstep run's logs streamed to disk (sim/runner/lockstep_log_streams.hpp: hal/linux's writer).
if(TARGET hip_sim_realtime)
  add_executable(test_lockstep_log_streams test_lockstep_log_streams.cpp)
  hip_target(test_lockstep_log_streams)
  target_link_libraries(test_lockstep_log_streams PRIVATE hip_sim_realtime GTest::gtest_main)
  gtest_discover_tests(test_lockstep_log_streams TEST_PREFIX "runner." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
endif()

# The node as the MCU builds it (control data in float: firmware/app/real.hpp) in the same lockstep
# closed loop: the node's and the runner's sources compiled again with HIP_APP_REAL_FLOAT into a
# test executable of their own (one binary cannot hold both variants of the node).
get_target_property(_app_dir hip_app SOURCE_DIR)
get_target_property(_app_src hip_app SOURCES)
list(TRANSFORM _app_src PREPEND ${_app_dir}/)
get_target_property(_runner_dir hip_sim_runner SOURCE_DIR)
get_target_property(_runner_src hip_sim_runner SOURCES)
list(TRANSFORM _runner_src PREPEND ${_runner_dir}/)
add_executable(test_closed_loop_float test_closed_loop.cpp ${_app_src} ${_runner_src})
hip_target(test_closed_loop_float)
target_compile_definitions(test_closed_loop_float PRIVATE HIP_APP_REAL_FLOAT HIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           HIP_BASELINE_DIR="${PROJECT_SOURCE_DIR}/tests/baselines"
                                                          HIP_PYTHON="${HIP_PYTHON}")
target_link_libraries(test_closed_loop_float PRIVATE hip_sim_lockstep hip_identify hip_host_protocol hip_sim_bus hip_plant hip_epos hip_canopen
                      hip_control hip_hal_virtual hip_hal_text fmt::fmt GTest::gtest_main)
gtest_discover_tests(test_closed_loop_float TEST_PREFIX "float_node." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

add_executable(bench_runner bench_runner.cpp)
hip_target(bench_runner)
target_link_libraries(bench_runner PRIVATE hip_sim_runner)
add_test(NAME runner_bench COMMAND bench_runner --seconds 0.5)
set_tests_properties(runner_bench PROPERTIES LABELS bench)

# hip-firmware and hip-sim as two real-time processes over the software bus on the paper
# trajectory, tracking within 2x of lockstep (same run), in a network namespace of its own.
if(TARGET hip-firmware AND TARGET hip-sim)
  add_test(NAME runner.two_process_paper
           COMMAND ${PROJECT_SOURCE_DIR}/tests/hal/run_in_netns.sh ${HIP_PYTHON}
                   ${CMAKE_CURRENT_SOURCE_DIR}/two_process_paper.py $<TARGET_FILE:hip-firmware> $<TARGET_FILE:hip-sim>)
  # Label realtime: two processes against the wall clock. In the default run since the real-time
  # sim phase-locks to the SYNC and the controller integrates the time that really passed (ratios
  # to lockstep 0.87-1.06 here, also with two CPU hogs beside it); RUN_SERIAL so that the suite's
  # other tests do not compete for the 2 cores. A machine stall during the motion spoils an attempt,
  # which is retried; a fault at start-up, or every attempt spoiled, fails (two_process_paper.py).
  set_tests_properties(runner.two_process_paper PROPERTIES LABELS "python;realtime" TIMEOUT 120
                       RUN_SERIAL TRUE)
  # The master lost mid-trajectory (SIGKILL, SIGSTOP), default parameters and the leg payload: the
  # drives hold the joint by themselves (6007 = 3, 605A = 6) and a new hip-firmware takes it over
  # (two_process_master_loss.py). The assertions are the mechanism's (rest within 2 deg: the
  # joint coasts for at most the drives' 15 ms consumer time at the trajectory's speed, then the
  # load-tuned hold settles; take-over within 0.5 deg), not timing's: a late master only lengthens
  # the silence. The default forms are 3 s of silence; the long form (label soak) holds 20 s.
  set(_ml_script ${CMAKE_CURRENT_SOURCE_DIR}/two_process_master_loss.py)
  foreach(_ml default:KILL:3 leg_payload:KILL:3 leg_payload:STOP:3 leg_payload:STOP:20)
    string(REPLACE ":" ";" _ml_parts ${_ml})
    list(GET _ml_parts 0 _ml_params)
    list(GET _ml_parts 1 _ml_signal)
    list(GET _ml_parts 2 _ml_silent)
    string(TOLOWER ${_ml_signal} _ml_sig)
    set(_ml_name runner.two_process_master_${_ml_sig}_${_ml_params}_${_ml_silent}s)
    add_test(NAME ${_ml_name}
             COMMAND ${PROJECT_SOURCE_DIR}/tests/hal/run_in_netns.sh ${HIP_PYTHON} ${_ml_script}
                     $<TARGET_FILE:hip-firmware> $<TARGET_FILE:hip-sim> ${_ml_signal} ${_ml_silent}
                     ${PROJECT_SOURCE_DIR}/config/${_ml_params}.toml)
    set(_ml_labels "python;realtime")
    if(_ml_silent GREATER 10)
      set(_ml_labels "python;realtime;soak;long")
    endif()
    set_tests_properties(${_ml_name} PROPERTIES LABELS "${_ml_labels}" TIMEOUT 120 RUN_SERIAL TRUE)
  endforeach()
endif()

# No log is lost: hip-firmware and hip-sim killed (SIGKILL) mid-trajectory leave their logs whole
# and complete up to 100 ms (plus a stated scheduling margin) before the kill; the pose log goes
# on once the master is gone. About 4 s; realtime like the test above.
if(TARGET hip-firmware AND TARGET hip-sim)
  add_test(NAME runner.kill_logs
           COMMAND ${PROJECT_SOURCE_DIR}/tests/hal/run_in_netns.sh ${HIP_PYTHON}
                   ${CMAKE_CURRENT_SOURCE_DIR}/kill_logs.py $<TARGET_FILE:hip-firmware> $<TARGET_FILE:hip-sim>)
  set_tests_properties(runner.kill_logs PROPERTIES LABELS "python;realtime" TIMEOUT 60 RUN_SERIAL TRUE)
endif()

# A lockstep run killed mid-run leaves its streamed logs behind: whole lines, byte prefixes of
# the full run's, the two logs cut within 100 ms of each other (lockstep_kill_logs.py).
if(TARGET hip-sim)
  add_test(NAME runner.lockstep_kill_logs
           COMMAND ${HIP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/lockstep_kill_logs.py $<TARGET_FILE:hip-sim>)
  set_tests_properties(runner.lockstep_kill_logs PROPERTIES LABELS python TIMEOUT 300)
endif()

# hip-sim's lockstep candump log read back exactly by python-can and by can-utils' log2asc.
if(TARGET hip-sim)
  add_test(NAME runner.lockstep_bus_log_reads_back
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_lockstep_log.sh $<TARGET_FILE:hip-sim> ${HIP_PYTHON}
                   ${PROJECT_SOURCE_DIR}/tests/hal/check_candump_log.py)
  set_tests_properties(runner.lockstep_bus_log_reads_back PROPERTIES LABELS python TIMEOUT 120)
endif()

# Each motor's step response with the default gains, near its stored figures (the tuning
# procedure's measurement, sim/runner/step_response.hpp).
if(TARGET hip-sim)
  add_test(NAME runner.step_response_default
           COMMAND ${HIP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_step_response.py $<TARGET_FILE:hip-sim>
                   ${PROJECT_SOURCE_DIR}/tests/baselines/step_response_default.json)
  set_tests_properties(runner.step_response_default PROPERTIES LABELS python TIMEOUT 120)
endif()

# hip-sim's --scenario front end: every row of the fault-reaction policy table prints
# its JSON and exits 0 only when recovered (the figures themselves: test_scenarios.cpp, test_reboot.cpp).
if(TARGET hip-sim)
  foreach(_scenario estop-reset drive-fault heartbeat-loss singular-recovery drive-reboot master-restart
                    master-kill master-stall)
    add_test(NAME runner.scenario_${_scenario}
             COMMAND $<TARGET_FILE:hip-sim> --lockstep --scenario ${_scenario} --params ${PROJECT_SOURCE_DIR}/config/leg_payload.toml --json)
    set_tests_properties(runner.scenario_${_scenario} PROPERTIES TIMEOUT 60
                         PASS_REGULAR_EXPRESSION "\"scenario\": \"${_scenario}\", \"pose_drift_deg\": [0-9.e+-]+, \"recovered\": true")
  endforeach()
endif()

# Identification in lockstep on perturbed plants (sim/runner/identify_run.hpp), three seeds.
add_executable(test_identify_lockstep test_identify_lockstep.cpp)
hip_target(test_identify_lockstep)
target_link_libraries(test_identify_lockstep PRIVATE hip_sim_runner GTest::gtest_main)
target_compile_definitions(test_identify_lockstep PRIVATE HIP_BASELINE_DIR="${PROJECT_SOURCE_DIR}/tests/baselines")
gtest_discover_tests(test_identify_lockstep TEST_PREFIX "runner." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# The host protocol's random-frame campaign (fuzz_host_frames.cpp): junk frames in the host range
# against the controller, three emulated drives and the plant in lockstep; the joint stays where
# the quiet run holds it and the refusal counters account for every frame. Short form in the
# default suite, a long one labelled fuzz.
add_executable(fuzz_host_frames fuzz_host_frames.cpp)
hip_target(fuzz_host_frames)
target_link_libraries(fuzz_host_frames PRIVATE hip_sim_runner)
add_test(NAME runner.fuzz_host_frames_short COMMAND fuzz_host_frames 1 5000 1)
set_tests_properties(runner.fuzz_host_frames_short PROPERTIES TIMEOUT 120)
add_test(NAME runner.fuzz_host_frames_long COMMAND fuzz_host_frames 2 500000 1)
set_tests_properties(runner.fuzz_host_frames_long PROPERTIES LABELS "fuzz;long" TIMEOUT 1800)
