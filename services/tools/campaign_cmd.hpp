// `mri campaign --episodes N --seed S [--jobs J] [--out DIR]`: N randomised closed-loop episodes at the
// shipped settings (config/), faster than real time, with a progress bar. Writes campaign.json and
// campaign.html (collisions, the distribution of minimum clearance, the worst episodes' seeds);
// `--replay SEED` runs one episode again exactly. Exit status 1 when any episode collided.
#pragma once

namespace mri::tools {
int campaign_command(int argc, char** argv);  // argv[0] is the first argument after "campaign"
}  // namespace mri::tools
