# The tree's formatting (.clang-format, 100 columns) checked in the default suite, so CI fails on
# an unformatted file; `scripts/hip format` fixes it.
add_test(NAME format.clang_format_clean
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_format.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(format.clang_format_clean PROPERTIES LABELS "format")
