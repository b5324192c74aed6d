# host_tools: hipctl and what a person at the bench uses.
hip_subdirs(hipctl)
