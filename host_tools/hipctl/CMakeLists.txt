# hipctl: the bench tool. One file per group of subcommands; main.cpp only wires them up.
add_executable(hipctl
  main.cpp
)
hip_target(hipctl)
target_link_libraries(hipctl PRIVATE CLI11::CLI11 fmt::fmt hip_hal)
target_compile_definitions(hipctl PRIVATE HIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}" HIP_PYTHON="${HIP_PYTHON}")
target_include_directories(hipctl PRIVATE ${PROJECT_SOURCE_DIR})
