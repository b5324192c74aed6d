# firmware: the controller. Its core (model, control, canopen, app) depends only on hal and Eigen.
hip_subdirs(model canopen control app)
if(NOT CMAKE_CROSSCOMPILING)
  hip_subdirs(port/linux)
else()
  hip_subdirs(port/stm32f405)
endif()
