# sim/mujoco: the hip joint as a MuJoCo model (MJCF generated from the parameters) and MuJoCo's
# closed-loop inverse dynamics, the independent check of firmware/model's dynamics.
add_library(hip_mujoco_model STATIC
  mechanism_mjcf.cpp
  mujoco_model.cpp
  closed_loop_inverse_dynamics.cpp)
target_link_libraries(hip_mujoco_model PUBLIC hip_model hip_mujoco PRIVATE fmt::fmt)
hip_target(hip_mujoco_model)
