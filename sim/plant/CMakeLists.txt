# sim/plant: the simulated hip joint: Simbody multibody mechanism, DC motor and encoder models.
# Simbody 3.7's config (Debian libsimbody-dev) exports imported targets SimTKcommon, SimTKmath and
# SimTKsimbody and lists them in Simbody_LIBRARIES; their include directory is
# /usr/include/simbody, so we include <Simbody.h> (SYSTEM, as for every imported target).
if(NOT HIP_HAVE_SIMBODY)
  message(FATAL_ERROR "Simbody not found: run scripts/setup (package libsimbody-dev)")
endif()
add_library(hip_plant STATIC
  chain_pose.cpp
  mechanism.cpp
  mechanism_integrators.cpp
  dc_motor.cpp
  encoder.cpp
  plant.cpp)
target_link_libraries(hip_plant PUBLIC hip_model Eigen3::Eigen PRIVATE ${Simbody_LIBRARIES})
target_compile_features(hip_plant PUBLIC cxx_std_20)
hip_target(hip_plant)
# Simbody 3.7's headers fail as C++20 (SimTK index types: operator== ambiguous with the reversed
# candidates C++20 adds), so the files that include them are compiled as C++17 (the last -std
# wins with GCC and Clang); they see only C++17-clean headers of ours (chain_pose.hpp,
# parameters.hpp, body_frames.hpp, and the internal simtk_geometry.hpp, gear_force.hpp, mechanism_impl.hpp).
# Debian builds Simbody without NDEBUG, and StateImpl.h lays out its inline CacheEntryInfo
# differently under NDEBUG: a Release -DNDEBUG copy of those inline members, emitted here and
# interposed over the library's, corrupts the state (a crash in realizeTopology once such a file
# holds a State). So these files are compiled without NDEBUG (-UNDEBUG), like the library; Eigen
# keeps its Release speed through EIGEN_NO_DEBUG.
set_source_files_properties(mechanism.cpp mechanism_integrators.cpp PROPERTIES COMPILE_OPTIONS "-std=c++17;-UNDEBUG"
  COMPILE_DEFINITIONS EIGEN_NO_DEBUG)
