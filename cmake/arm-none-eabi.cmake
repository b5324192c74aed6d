# cmake/arm-none-eabi.cmake: cross toolchain for the STM32F405 (Cortex-M4F) firmware image.
# Debian's gcc-arm-none-eabi + libstdc++-arm-none-eabi-newlib (newlib-nano). Single-precision FPU
# with the hard-float ABI; no exceptions, no RTTI, no thread-safe statics (one core, statics are
# built before interrupts are enabled); sections per function so --gc-sections keeps the image
# small; -fstack-usage writes a .su file per object and -fcallgraph-info=su a call graph with each
# function's frame (.ci), from which tests/mcu/check_image.py works out the cycle's deepest chain.
# The heap is refused at link time by firmware/port/stm32f405 (see its CMakeLists.txt).
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
find_program(CMAKE_OBJCOPY arm-none-eabi-objcopy REQUIRED)
find_program(CMAKE_SIZE arm-none-eabi-size REQUIRED)

# A bare-metal compiler cannot link a test program without a linker script and startup code.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(HIP_MCU_CPU_FLAGS "-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard")
set(CMAKE_C_FLAGS_INIT "${HIP_MCU_CPU_FLAGS} -ffunction-sections -fdata-sections -fstack-usage -fcallgraph-info=su")
# -D_GNU_SOURCE: g++ on Linux predefines it, so host code sees newlib's M_PI etc. the same way.
set(CMAKE_CXX_FLAGS_INIT
    "${HIP_MCU_CPU_FLAGS} -D_GNU_SOURCE -ffunction-sections -fdata-sections -fstack-usage -fcallgraph-info=su -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-use-cxa-atexit")
set(CMAKE_ASM_FLAGS_INIT "${HIP_MCU_CPU_FLAGS}")
# nano.specs: newlib-nano (small libc/libm). No nosys.specs: _sbrk stays undefined on purpose.
set(CMAKE_EXE_LINKER_FLAGS_INIT "${HIP_MCU_CPU_FLAGS} --specs=nano.specs -nostartfiles -Wl,--gc-sections")

# Libraries from the cross sysroot only; headers and package configs may come from the host too
# (Eigen is header-only and architecture-independent); programs always from the host.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
