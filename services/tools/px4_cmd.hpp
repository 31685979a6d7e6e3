// `mri px4 status|offboard|hold|land|arm|disarm`: PX4's state, and the mode and arming requests a
// pilot's ground station would send, through PX4's uXRCE-DDS topics.
#pragma once

namespace mri::tools {
int px4_command(int argc, char** argv);  // argv[0] is the verb
}
