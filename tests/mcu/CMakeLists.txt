# tests/mcu: the STM32F405 port. Label 'mcu', part of the default run.
#   mcu.<Suite>.<test>          host unit tests of the port's pure parts (bit timing, filters,
#                               mailbox words, ESR, ring, clock plan)
#   mcu.image_size              flash/RAM use of the image against the limits, cycle stack frames
#   mcu.no_heap_link_fails      an image that calls malloc/new must fail to link
#   mcu.qemu_selftest           boots the self-test image in QEMU netduinoplus2 (-icount shift=0),
#                               prints instructions_per_cycle, checks it is under 50,000
#   mcu.selftest_matches_host   the QEMU run's records against the same self-test in double
#   mcu.firmware_image_size     flash/RAM of the production image (the node on CAN1)
#   mcu.qemu_firmware_boots     boots the ODrive image in QEMU (console UART4): the node cycles, no
#                               missed tick, the stack, the idle cycle's instructions, the feed gap
#                               and the logging against the watchdog budget (watchdog_budget.hpp)
#   mcu.qemu_firmware_plain_boots  the same for the plain board's image (console USART1)
#   mcu.qemu_closed_loop        the production image (CAN through semihosting) closing the loop
#                               on the paper trajectory against the drives and the plant
#                               (qemu_bridge), within 2x of lockstep; ends with the mcu_closed_loop line
#   mcu.cycle_budget            that run's whole session (enable, paper, a move, a move stopped
#                               midway by a hold, a jog, disable):
#                               every main-loop pass's cost by mode against a stored baseline;
#                               ends with the mcu_cycle_budget line (check_cycle_budget.py)
#   mcu.soft_double_<image>     no double-precision soft-float routine reachable from the cycle
#                               (check_soft_double.py: the ELF's call graph); ..._sees_startup
#                               shows the check finds them where they are (start-up)
#   mcu.flash_image_<board>     the image's load address and vector table against the board's
#                               memory map; the commands `scripts/hip flash --dry-run` prints
#   mcu.param_flash_sectors     the parameter record's two flash sectors against RM0090's sector
#                               map, the linker script and every production image (no overlap)
#   mcu.McuCycleWaits.*, mcu.McuLog.*, mcu.McuBoard.*  the main loop, log and board pins on a
#                               simulated chip (fake_chip.hpp): no polled wait in the cycle path
# The image is cross-built from this (host) build as an external project, so `cmake --build`
# builds it too (the port compiles at -O2 in every non-Debug build type; see its CMakeLists.txt).
find_package(Threads REQUIRED)

add_executable(mcu_port_test mcu_port_test.cpp mcu_estop_test.cpp)
target_include_directories(mcu_port_test PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(mcu_port_test PRIVATE hip_hal GTest::gtest_main Threads::Threads)
hip_target(mcu_port_test)
gtest_discover_tests(mcu_port_test TEST_PREFIX "mcu." DISCOVERY_TIMEOUT 60 PROPERTIES LABELS mcu)

# The port's drivers and the production image's main loop, compiled for the host against a
# simulated register file (fake_chip.hpp): no polled wait in the cycle path, the log's ring, the
# board definitions and the pins they leave driven.
add_executable(mcu_fake_chip_test
  mcu_cycle_waits_test.cpp mcu_board_test.cpp mcu_flash_test.cpp fake_chip.cpp
  ${PROJECT_SOURCE_DIR}/firmware/port/stm32f405/flash_param_storage.cpp
  ${PROJECT_SOURCE_DIR}/firmware/port/stm32f405/bxcan.cpp
  ${PROJECT_SOURCE_DIR}/firmware/port/stm32f405/gpio.cpp
  ${PROJECT_SOURCE_DIR}/firmware/port/stm32f405/main_loop.cpp
  ${PROJECT_SOURCE_DIR}/firmware/port/stm32f405/systick_tick.cpp
  ${PROJECT_SOURCE_DIR}/firmware/port/stm32f405/uart_log.cpp
  ${PROJECT_SOURCE_DIR}/firmware/port/stm32f405/watchdog.cpp)
target_include_directories(mcu_fake_chip_test PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(mcu_fake_chip_test PRIVATE HIP_PORT_HOST_REGISTERS)
target_link_libraries(mcu_fake_chip_test PRIVATE hip_app hip_model hip_hal GTest::gtest_main)
hip_target(mcu_fake_chip_test)
# The drivers' read-modify-writes of registers (reg(x) |= bit) are the idiom C++20 deprecates for
# volatile (-Wvolatile, on by default in host g++); on registers they are what is meant.
target_compile_options(mcu_fake_chip_test PRIVATE -Wno-volatile)
gtest_discover_tests(mcu_fake_chip_test TEST_PREFIX "mcu." DISCOVERY_TIMEOUT 60 PROPERTIES LABELS mcu)

# The drives and plant on the other side of the closed-loop emulation image's semihosting pipes.
add_executable(qemu_bridge qemu_bridge.cpp)
target_include_directories(qemu_bridge PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(qemu_bridge PRIVATE hip_epos hip_plant hip_host_protocol hip_model)
hip_target(qemu_bridge)

add_executable(mcu_selftest_compare mcu_selftest_compare.cpp)
target_include_directories(mcu_selftest_compare PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(mcu_selftest_compare PRIVATE hip_model Eigen3::Eigen GTest::gtest)
hip_target(mcu_selftest_compare)

find_program(HIP_ARM_GXX arm-none-eabi-g++)
find_program(HIP_ARM_SIZE arm-none-eabi-size)
find_program(HIP_ARM_NM arm-none-eabi-nm)
find_program(HIP_ARM_READELF arm-none-eabi-readelf)
find_program(HIP_ARM_OBJDUMP arm-none-eabi-objdump)
find_program(HIP_QEMU_ARM qemu-system-arm)
if(NOT HIP_ARM_GXX OR NOT HIP_ARM_SIZE OR NOT HIP_ARM_NM OR NOT HIP_ARM_READELF OR NOT HIP_ARM_OBJDUMP
   OR NOT HIP_QEMU_ARM)
  # Fail loudly rather than skip: the evidence must not silently disappear from the run.
  add_test(NAME mcu.toolchain_present
           COMMAND ${CMAKE_COMMAND} -E echo "arm-none-eabi-g++/size or qemu-system-arm not found: run scripts/setup")
  set_tests_properties(mcu.toolchain_present PROPERTIES LABELS mcu WILL_FAIL ON)
  return()
endif()

include(ExternalProject)
set(HIP_MCU_BUILD_DIR ${CMAKE_BINARY_DIR}/stm32f405)
set(HIP_MCU_IMAGE ${HIP_MCU_BUILD_DIR}/firmware/port/stm32f405/hip_stm32f405_selftest.elf)
set(HIP_MCU_IMAGES ${HIP_MCU_BUILD_DIR}/firmware/port/stm32f405)
set(HIP_MCU_FIRMWARE ${HIP_MCU_IMAGES}/hip_stm32f405_firmware_odrive_v3.elf)
set(HIP_MCU_FIRMWARE_PLAIN ${HIP_MCU_IMAGES}/hip_stm32f405_firmware_plain_f405.elf)
set(HIP_MCU_FIRMWARE_QEMU ${HIP_MCU_IMAGES}/hip_stm32f405_firmware_qemu.elf)
ExternalProject_Add(hip_stm32f405_image
  SOURCE_DIR ${PROJECT_SOURCE_DIR}
  BINARY_DIR ${HIP_MCU_BUILD_DIR}
  # No compiler launcher (a CMAKE_<LANG>_COMPILER_LAUNCHER=ccache in the environment would be
  # inherited): mcu.image_size reads the compiler's call-graph side files (-fcallgraph-info),
  # which ccache before 4.8 (Debian 12 has 4.7) does not reproduce on a cache hit.
  CMAKE_ARGS -DCMAKE_TOOLCHAIN_FILE=${PROJECT_SOURCE_DIR}/cmake/arm-none-eabi.cmake
             -DCMAKE_BUILD_TYPE=Release -DCMAKE_C_COMPILER_LAUNCHER= -DCMAKE_CXX_COMPILER_LAUNCHER=
  BUILD_COMMAND ${CMAKE_COMMAND} --build ${HIP_MCU_BUILD_DIR} --target hip_stm32f405_selftest
                hip_stm32f405_firmware_odrive_v3 hip_stm32f405_firmware_plain_f405
                hip_stm32f405_firmware_qemu
  BUILD_BYPRODUCTS ${HIP_MCU_IMAGE} ${HIP_MCU_FIRMWARE} ${HIP_MCU_FIRMWARE_PLAIN} ${HIP_MCU_FIRMWARE_QEMU}
  INSTALL_COMMAND ""
  BUILD_ALWAYS ON)

add_test(NAME mcu.image_size
         COMMAND ${HIP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_image.py ${HIP_ARM_SIZE}
                 ${HIP_MCU_IMAGE} ${HIP_MCU_BUILD_DIR}/firmware/port/stm32f405
                 --flash-limit 262144 --ram-limit 65536)
add_test(NAME mcu.no_heap_link_fails
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${HIP_MCU_BUILD_DIR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_link_failure.cmake)
set(HIP_MCU_LOG ${CMAKE_CURRENT_BINARY_DIR}/qemu_selftest.log)
add_test(NAME mcu.qemu_selftest
         COMMAND ${HIP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/run_qemu.py ${HIP_QEMU_ARM}
                 ${HIP_MCU_IMAGE} ${HIP_MCU_LOG} --timeout 90 --max-instructions 50000)
add_test(NAME mcu.selftest_matches_host COMMAND mcu_selftest_compare ${HIP_MCU_LOG})
add_test(NAME mcu.firmware_image_size
         COMMAND ${HIP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_image.py ${HIP_ARM_SIZE}
                 ${HIP_MCU_FIRMWARE} ${HIP_MCU_BUILD_DIR}/firmware/port/stm32f405 --sizes-only
                 --flash-limit 262144 --ram-limit 131072)
add_test(NAME mcu.qemu_firmware_boots
         COMMAND ${HIP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/run_qemu_firmware.py ${HIP_QEMU_ARM}
                 ${HIP_MCU_FIRMWARE} ${CMAKE_CURRENT_BINARY_DIR}/qemu_firmware.log --timeout 90
                 --max-instructions 50000 --console-serial 3)
# Each board's image against its memory map, and `scripts/hip flash --dry-run` against the image.
foreach(board odrive_v3 plain_f405)
  add_test(NAME mcu.flash_image_${board}
           COMMAND ${HIP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_flash_image.py ${HIP_ARM_NM}
                   ${HIP_ARM_READELF} ${HIP_MCU_IMAGES}/hip_stm32f405_firmware_${board}.elf
                   ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR} ${board})
  set_tests_properties(mcu.flash_image_${board} PROPERTIES LABELS mcu TIMEOUT 60)
endforeach()
# The parameter record's flash sectors against RM0090's sector map, the linker script and the images.
add_test(NAME mcu.param_flash_sectors
         COMMAND ${HIP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_param_sectors.py ${HIP_ARM_READELF}
                 ${PROJECT_SOURCE_DIR} ${HIP_MCU_FIRMWARE} ${HIP_MCU_FIRMWARE_PLAIN} ${HIP_MCU_FIRMWARE_QEMU})
set_tests_properties(mcu.param_flash_sectors PROPERTIES LABELS mcu TIMEOUT 60)
# The plain board's image: its console is USART1, QEMU's first serial.
add_test(NAME mcu.qemu_firmware_plain_boots
         COMMAND ${HIP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/run_qemu_firmware.py ${HIP_QEMU_ARM}
                 ${HIP_MCU_FIRMWARE_PLAIN} ${CMAKE_CURRENT_BINARY_DIR}/qemu_firmware_plain.log
                 --timeout 90 --max-instructions 50000 --console-serial 0)
set_tests_properties(mcu.firmware_image_size mcu.qemu_firmware_boots mcu.qemu_firmware_plain_boots
                     PROPERTIES LABELS mcu TIMEOUT 120)
# The production image closing the loop under QEMU against the drives and the plant (qemu_bridge)
# on the paper trajectory, against the host lockstep run.
if(TARGET hip-sim)
  add_test(NAME mcu.qemu_closed_loop
           COMMAND ${HIP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/run_qemu_closed_loop.py ${HIP_QEMU_ARM}
                   ${HIP_MCU_FIRMWARE_QEMU} $<TARGET_FILE:qemu_bridge> $<TARGET_FILE:hip-sim>
                   ${CMAKE_CURRENT_BINARY_DIR}/qemu_closed_loop.log --timeout 540)
  set_tests_properties(mcu.qemu_closed_loop PROPERTIES LABELS mcu TIMEOUT 600
                       FIXTURES_SETUP mcu_session_log)
  # The same run's whole session: every pass's cost against tests/baselines/mcu_cycle_budget.txt.
  add_test(NAME mcu.cycle_budget
           COMMAND ${HIP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_cycle_budget.py
                   ${CMAKE_CURRENT_BINARY_DIR}/qemu_closed_loop.log ${HIP_ARM_OBJDUMP} ${HIP_MCU_FIRMWARE_QEMU}
                   ${PROJECT_SOURCE_DIR}/tests/baselines/mcu_cycle_budget.txt)
  set_tests_properties(mcu.cycle_budget PROPERTIES LABELS mcu TIMEOUT 60 FIXTURES_REQUIRED mcu_session_log)
endif()
# No double-precision soft-float routine reachable from the cycle of any image that runs the node.
foreach(image odrive_v3 plain_f405 qemu)
  add_test(NAME mcu.soft_double_${image}
           COMMAND ${HIP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_soft_double.py ${HIP_ARM_OBJDUMP}
                   ${HIP_MCU_IMAGES}/hip_stm32f405_firmware_${image}.elf)
  set_tests_properties(mcu.soft_double_${image} PROPERTIES LABELS mcu TIMEOUT 60)
endforeach()
# The check can fail: from the node's constructor (start-up: parameters and bus load in double) it
# finds the sites, so an empty cycle is a finding, not a blind scan.
add_test(NAME mcu.soft_double_check_sees_startup
         COMMAND ${HIP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_soft_double.py ${HIP_ARM_OBJDUMP}
                 ${HIP_MCU_FIRMWARE} --root _ZN3hip3app14ControllerNodeC1ERNS_3hal6CanBusERKNS2_5ClockERKNS0_10NodeConfigE)
set_tests_properties(mcu.soft_double_check_sees_startup PROPERTIES LABELS mcu TIMEOUT 60 WILL_FAIL ON)
set_tests_properties(mcu.image_size mcu.no_heap_link_fails mcu.qemu_selftest
                     mcu.selftest_matches_host PROPERTIES LABELS mcu TIMEOUT 120)
set_tests_properties(mcu.qemu_selftest PROPERTIES FIXTURES_SETUP mcu_qemu_log)
set_tests_properties(mcu.selftest_matches_host PROPERTIES FIXTURES_REQUIRED mcu_qemu_log)
# The heap probe builds in the same cross tree as the image: never at the same time.
set_tests_properties(mcu.no_heap_link_fails PROPERTIES RESOURCE_LOCK hip_stm32f405_build)
