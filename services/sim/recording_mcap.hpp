// A run's Recording (recording.hpp) from the recorder's MCAP file (recording.mcap): every message is
// decoded from its CDR bytes and taken at its log time, the time it reached the recorder on the
// pipeline's clock. The two latencies the report shows are measured from those times: a cloud's
// capture to the map/local that holds it, and a user force to the control step that used it.
#pragma once

#include <string>

#include "recording.hpp"

namespace mri::sim {

struct RecordingReadStats {
  std::uint64_t messages = 0;
  std::uint64_t undecodable = 0;   // messages whose bytes are not their channel's type
  std::uint64_t bad_voxels = 0;    // map/voxels whose layout is not the mapping service's
  bool truncated = false;          // the recorder was killed: the file ends before its summary
};

// The odometry and the true pose are kept at most pose_rate_hz (the report's plots and metrics need
// no more). Throws std::runtime_error when the file is no recording.
Recording recording_from_mcap(const std::string& path, double pose_rate_hz = 50, RecordingReadStats* stats = nullptr);

// The vehicle's setpoint trace (lines "setpoint stamp ns,received ns") joined with the recording's
// chains: fills pull.step_to_setpoint_s and pull.input_to_setpoint_s. Returns the lines it could not
// read (a run that was killed may leave one cut short).
std::size_t join_setpoint_trace(Recording& rec, const std::string& path);

}  // namespace mri::sim
