// `mri topic list|echo|hz`.
#pragma once

namespace mri::tools {
int topic_command(int argc, char** argv);  // argv[0] is "list", "echo" or "hz"
}
