# tests/setup: the fresh-machine contract of scripts/setup. setup.commands_have_packages scans the
# tests, scripts and CI for the commands and Python modules they call and fails naming any whose
# Debian package scripts/setup does not install; the second test shows that it can fail (the same
# check with iproute2 taken off the list must name `ip`).
add_test(NAME setup.commands_have_packages
         COMMAND ${HIP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_commands_have_packages.py ${PROJECT_SOURCE_DIR})
add_test(NAME setup.commands_check_fails_without_a_package
         COMMAND ${HIP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_commands_have_packages.py ${PROJECT_SOURCE_DIR}
                 --without iproute2)
