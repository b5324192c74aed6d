// host_tools/hipctl/motion_client.hpp: the pieces of `hipctl run` (motion_commands.cpp) that other
// commands reuse: a trajectory table checked and uploaded into the controller, and a motion
// followed on the status frames until the controller leaves `moving`.
#pragma once

#include <string>
#include <string_view>

#include "host_tools/hipctl/host_client.hpp"
#include "host_tools/hipctl/trajectory_file.hpp"

namespace hip::tools {

// BadInput for a table the controller cannot take (rows, workspace), Failure for a refusal.
void upload_table(HostClient& c, const std::string& path, const QTrajectoryFile& file);
// Prints progress and the tracking summary; Failure if it is still moving after limit_s or ends in
// fault.
void follow_motion(HostClient& c, std::string_view what, double limit_s);

}  // namespace hip::tools
