// `mri record` and `mri play`: pipeline topics into an MCAP file (ros2 profile) and back onto DDS.
#pragma once

namespace mri::tools {

int record_command(int argc, char** argv);
int play_command(int argc, char** argv);

}  // namespace mri::tools
