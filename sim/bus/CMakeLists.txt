# sim/bus: bus glue of the lockstep runner beyond hal/virtual: identifier arbitration.
add_library(hip_sim_bus INTERFACE)
target_link_libraries(hip_sim_bus INTERFACE hip_hal_virtual)
