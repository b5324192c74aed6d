// firmware/control/instantiate.cpp: explicit instantiations of the control core for float (the
// Cortex-M4F build) and double (host, simulator, tests), so that both compile with -Werror in
// every build, not only when some test happens to use them.
#include "firmware/control/controller.hpp"
#include "firmware/control/pid.hpp"
#include "firmware/control/rate_filter.hpp"
#include "firmware/control/supervisor.hpp"
#include "firmware/control/trajectory_jog.hpp"
#include "firmware/control/trajectory_player.hpp"

namespace hip::control {

template class Pid<float>;
template class Pid<double>;
template class RateFilter<float>;
template class RateFilter<double>;
template class Supervisor<float>;
template class Supervisor<double>;
template class JogGenerator<float>;
template class JogGenerator<double>;
template class QuinticSegment<float>;
template class QuinticSegment<double>;
template class TableTrajectory<float, 64>;
template class TableTrajectory<double, 64>;
template class TrajectoryPlayer<float, 64>;
template class TrajectoryPlayer<double, 64>;
template class Controller<float, 1024>;
template class Controller<double, 1024>;

}  // namespace hip::control
