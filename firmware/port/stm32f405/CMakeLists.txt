# firmware/port/stm32f405: the bare-metal port for the STM32F405 (Cortex-M4F), cross-compiled with
# cmake/arm-none-eabi.cmake. Targets:
#   hip_stm32f405_port       startup, clock tree, GPIO, tick, watchdog, log, semihosting, bxCAN
#   hip_stm32f405_firmware_<board>  the production image (ELF + BIN) for each board of
#                            HIP_MCU_BOARDS: the controller node on CAN1 (firmware_main.cpp,
#                            main_loop.cpp); booted under QEMU by tests/mcu
#   hip_stm32f405_firmware_qemu  the same sources with CAN through a semihosting bridge: the
#                            closed loop under QEMU (tests/mcu/run_qemu_closed_loop.py)
#   hip_stm32f405_selftest   the self-test image (ELF + BIN): the control cycle against a plant
#                            stand-in, run under QEMU netduinoplus2 by tests/mcu
#   hip_stm32f405_heap_probe (not built by default) an image that calls malloc and new: its link
#                            must fail; tests/mcu builds it and expects the failure
# No heap: _sbrk is never defined (no nosys.specs), and malloc/calloc/realloc/free and the
# allocating operator new are wrapped to symbols nobody defines, so a reference to any of them
# fails the link with "undefined reference to __wrap_malloc" (or _new...).
set(HIP_MCU_LINKER_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/stm32f405.ld)
set(HIP_MCU_NO_HEAP_FLAGS
    -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc -Wl,--wrap=free
    -Wl,--wrap=_malloc_r -Wl,--wrap=_calloc_r -Wl,--wrap=_realloc_r -Wl,--wrap=_free_r
    -Wl,--wrap=_Znwj -Wl,--wrap=_Znaj -Wl,--wrap=_ZnwjRKSt9nothrow_t -Wl,--wrap=_ZnajRKSt9nothrow_t)

add_library(hip_stm32f405_port STATIC
  bxcan.cpp clock_tree.cpp gpio.cpp runtime.cpp semihosting.cpp semihosting_can.cpp startup.cpp
  systick_tick.cpp uart_log.cpp watchdog.cpp)
target_include_directories(hip_stm32f405_port PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hip_stm32f405_port PUBLIC hip_hal)
# Eigen: no allocation ever (an attempt asserts), no SIMD paths (the M4 has none Eigen uses).
target_compile_definitions(hip_stm32f405_port PUBLIC EIGEN_NO_MALLOC EIGEN_DONT_VECTORIZE
                           EIGEN_NO_DEBUG)
# -O2 whatever the build type (the stm32f405 preset says MinSizeRel): with -Os GCC stops inlining
# Eigen's small fixed-size functions and the control cycle takes ~5x the instructions (measured:
# 47,000 vs 9,800 per cycle for the model-only cycle), for ~4 KB of flash saved out of 1 MB.
target_compile_options(hip_stm32f405_port PUBLIC $<$<NOT:$<CONFIG:Debug>>:-O2>)
target_link_options(hip_stm32f405_port PUBLIC -T${HIP_MCU_LINKER_SCRIPT} ${HIP_MCU_NO_HEAP_FLAGS}
                    -Wl,--print-memory-usage)
hip_target(hip_stm32f405_port)

# hip_mcu_image(NAME SOURCES...): an ELF, its BIN and a map file.
function(hip_mcu_image name)
  add_executable(${name} ${ARGN})
  set_target_properties(${name} PROPERTIES SUFFIX .elf LINK_DEPENDS ${HIP_MCU_LINKER_SCRIPT})
  target_link_libraries(${name} PRIVATE hip_stm32f405_port hip_model)
  target_link_options(${name} PRIVATE -Wl,-Map=$<TARGET_FILE_DIR:${name}>/${name}.map)
  hip_target(${name})
  add_custom_command(TARGET ${name} POST_BUILD
    COMMAND ${CMAKE_OBJCOPY} -O binary $<TARGET_FILE:${name}> $<TARGET_FILE_DIR:${name}>/${name}.bin
    COMMAND ${CMAKE_SIZE} $<TARGET_FILE:${name}>
    VERBATIM)
endfunction()

# One production image per board (board.hpp, boards/*.hpp): hip_stm32f405_firmware_<board>.
set(HIP_MCU_BOARDS odrive_v3 plain_f405 CACHE STRING "boards to build the production image for")
foreach(board IN LISTS HIP_MCU_BOARDS)
  if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/boards/${board}.hpp)
    message(FATAL_ERROR "HIP_MCU_BOARDS: no board '${board}' in firmware/port/stm32f405/boards")
  endif()
  hip_mcu_image(hip_stm32f405_firmware_${board} firmware_main.cpp main_loop.cpp flash_param_storage.cpp)
  target_link_libraries(hip_stm32f405_firmware_${board} PRIVATE hip_app)
  target_compile_definitions(hip_stm32f405_firmware_${board} PRIVATE HIP_MCU_BOARD=${board})
endforeach()

# The closed-loop emulation image: the production sources on the plain board (console USART1,
# QEMU's first serial) with CAN exchanged for the semihosting bridge (semihosting_can.hpp). Only
# for QEMU; tests/mcu runs it against the drives and plant (run_qemu_closed_loop.py).
hip_mcu_image(hip_stm32f405_firmware_qemu firmware_main.cpp main_loop.cpp flash_param_storage.cpp)
target_link_libraries(hip_stm32f405_firmware_qemu PRIVATE hip_app)
target_compile_definitions(hip_stm32f405_firmware_qemu PRIVATE HIP_MCU_BOARD=plain_f405 HIP_MCU_CAN_SEMIHOSTING)

hip_mcu_image(hip_stm32f405_selftest selftest/main.cpp)

hip_mcu_image(hip_stm32f405_heap_probe heap_probe.cpp)
set_target_properties(hip_stm32f405_heap_probe PROPERTIES EXCLUDE_FROM_ALL ON)
