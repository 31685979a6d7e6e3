// `mri map save|export|clear`.
#pragma once

namespace mri::tools {
int map_command(int argc, char** argv);  // argv[0] is "save", "export" or "clear"
}
