# tests: GoogleTest unit and integration tests, fuzz targets and benchmarks, one folder per area.
# Labels: 'long' (soak, long fuzz: left out of the default run), 'vcan' (SocketCAN in a VM),
# 'mcu' (the STM32F405 image under QEMU), 'python' (python-can interop), 'unit' (the fast unit
# tests: what `scripts/hip sanitize` runs under ASan + UBSan).
include(GoogleTest)

# The target `unit_tests` builds every executable whose tests carry the label 'unit'.
add_custom_target(unit_tests)

# hip_unit_tests(TARGET [gtest_discover_tests options]): discovers TARGET's GoogleTest cases with
# the label 'unit' and adds TARGET to `unit_tests`. For executables that are fast and need no
# wall-clock timing, other processes or a network: they also run under the sanitizers in CI.
function(hip_unit_tests target)
  gtest_discover_tests(${target} ${ARGN} PROPERTIES LABELS unit)
  add_dependencies(unit_tests ${target})
endfunction()

hip_subdirs(common setup docs layering format model identify mujoco hal canopen epos plant control app host_tools mcu bench runner sanitize)
