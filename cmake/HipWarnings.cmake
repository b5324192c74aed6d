# Project-wide warning flags: every target of ours compiles with -Wall -Wextra -Wpedantic -Werror.
# Third-party headers are included as SYSTEM so their warnings do not fail our build.
add_library(hip_warnings INTERFACE)
target_compile_options(hip_warnings INTERFACE -Wall -Wextra -Wpedantic -Werror)

if(HIP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# hip_target(NAME): apply our warnings to a target of ours.
function(hip_target name)
  target_link_libraries(${name} PRIVATE hip_warnings)
endfunction()

# hip_subdirs(a b c): add each listed subdirectory that has a CMakeLists.txt. Lets each area
# (model, canopen, ...) own its build file without one shared list to edit.
macro(hip_subdirs)
  foreach(_d ${ARGN})
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_d}/CMakeLists.txt)
      add_subdirectory(${_d})
    endif()
  endforeach()
endmacro()
