# tests/sanitize: in a sanitizer build (HIP_SANITIZE=ON), proof that a finding fails the run: a
# heap overflow must stop its program with AddressSanitizer's report, a signed overflow with
# UBSan's, both with a non-zero exit. If the flags or the options scripts/hip sanitize sets were
# lost, these programs would run to the end and the tests fail. Label unit, like the tests they
# guard.
if(NOT HIP_SANITIZE)
  return()
endif()
foreach(_probe asan_probe ubsan_probe)
  add_executable(${_probe} ${_probe}.cpp)
  hip_target(${_probe})
  add_dependencies(unit_tests ${_probe})
endforeach()
add_test(NAME sanitize.asan_finding_fails
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/expect_finding.sh $<TARGET_FILE:asan_probe>
                 "ERROR: AddressSanitizer: heap-buffer-overflow")
add_test(NAME sanitize.ubsan_finding_fails
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/expect_finding.sh $<TARGET_FILE:ubsan_probe>
                 "runtime error: signed integer overflow")
set_tests_properties(sanitize.asan_finding_fails sanitize.ubsan_finding_fails PROPERTIES LABELS unit)
