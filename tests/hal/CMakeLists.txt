# tests/hal: the CAN backends, clocks, bus strings, candump text; python-can interop (label
# python), SocketCAN on a real kernel in a VM (label vcan), and the bus benchmark (label bench).
add_executable(test_hal_virtual test_virtual_bus.cpp)
hip_target(test_hal_virtual)
target_link_libraries(test_hal_virtual PRIVATE hip_hal_virtual GTest::gtest_main Threads::Threads)
gtest_discover_tests(test_hal_virtual DISCOVERY_TIMEOUT 60)
