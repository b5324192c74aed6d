# tests: GoogleTest unit and integration tests, fuzz targets and benchmarks, one folder per area.
# Labels: 'long' (soak, long fuzz: left out of the default run), 'vcan' (SocketCAN in a VM),
# 'mcu' (the STM32F405 image under QEMU), 'python' (python-can interop).
include(GoogleTest)
hip_subdirs(common setup docs layering model mujoco hal canopen epos plant control app host_tools mcu bench runner)
