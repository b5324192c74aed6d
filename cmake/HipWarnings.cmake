# Project-wide warning flags: every target of ours compiles with -Wall -Wextra -Wpedantic -Werror.
# Third-party headers are included as SYSTEM so their warnings do not fail our build.
add_library(hip_warnings INTERFACE)
target_compile_options(hip_warnings INTERFACE -Wall -Wextra -Wpedantic -Werror)

# Sanitizers: every finding is fatal (-fno-sanitize-recover for UBSan; ASan halts by default).
# -O1 -g1 come after the build type's flags and win: the sanitizers' usual optimisation level, and
# line tables, all a report's stack trace needs, instead of full debug info, which more than
# doubles the compile time of the Eigen-heavy model and control code.
if(HIP_SANITIZE)
  # GCC 12's flow analysis cannot see through the instrumentation and reports libstdc++'s own
  # std::function state (inside std::regex) as maybe uninitialized; only in these builds.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
                      -O1 -g1 -Wno-maybe-uninitialized)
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
