// `mri sim [scenario]`: the full simulation. Writes each process's config for the run, starts every
// process through the launcher (config/launch/sim.yaml), stops them when the scripted person is done,
// and writes report.json and report.html; the exit status says whether the pass criteria held.
#pragma once

namespace mri::tools {
int sim_command(int argc, char** argv);  // argv[0] is the first argument after "sim"
}  // namespace mri::tools
