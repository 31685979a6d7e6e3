// `mri msgs`: the pipeline's message types as ROS 2 sees them (type hashes, ros2msg schemas), and
// mri_msgs written out as a ROS 2 package.
#pragma once

namespace mri::tools {

int msgs_command(int argc, char** argv);

}  // namespace mri::tools
