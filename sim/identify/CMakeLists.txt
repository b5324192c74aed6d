# sim/identify: dynamic parameter identification (host side, heap and dynamic Eigen): the
# regressor from the firmware's model, base parameters, excitation design, the weighted least
# squares fit and the recording's filtering. Used by hip-sim --identify and hipctl identify.
add_library(hip_identify STATIC
  regressor.cpp
  base_parameters.cpp
  excitation.cpp
  band_limit.cpp
  fit.cpp
  recording.cpp
  report.cpp)
hip_target(hip_identify)
target_link_libraries(hip_identify PUBLIC hip_model Eigen3::Eigen PRIVATE fmt::fmt)
