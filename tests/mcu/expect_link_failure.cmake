# tests/mcu/expect_link_failure.cmake: builds hip_stm32f405_heap_probe (an image that calls malloc
# and new) in the cross build and passes only if the link fails on exactly those: the no-heap rule
# is enforced by the linker. Usage: cmake -DBUILD_DIR=<cross build dir> -P expect_link_failure.cmake
execute_process(COMMAND ${CMAKE_COMMAND} --build ${BUILD_DIR} --target hip_stm32f405_heap_probe
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
set(all "${out}${err}")
if(rc EQUAL 0)
  message(FATAL_ERROR "the heap probe linked: malloc/new are not refused")
endif()
# malloc, and operator new[] (_Znaj: new[](unsigned int), the probe's array new).
foreach(sym __wrap_malloc __wrap__Znaj)
  if(NOT all MATCHES "undefined reference to `${sym}'")
    message(FATAL_ERROR "the heap probe failed, but not on ${sym}:\n${all}")
  endif()
endforeach()
message(STATUS "heap probe link refused as required: undefined __wrap_malloc and __wrap__Znaj")
