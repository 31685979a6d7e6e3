// What puts the services in the ROS 2 graph: rmw_dds_common/msg/ParticipantEntitiesInfo, the sample
// a participant publishes on `ros_discovery_info` with its nodes and the GIDs of each node's readers
// and writers, in the CDR bytes ROS 2 reads. No DDS here: the bytes are written by the caller.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace mri::dds {

// A DDS GUID: the 12-byte prefix of the participant, then the 4-byte entity id.
using Guid = std::array<std::uint8_t, 16>;

// rmw_dds_common/msg/Gid: char[24] in Humble (the GUID, then zeros), char[16] from Jazzy on.
enum class GidLayout { humble, jazzy };
inline std::size_t gid_bytes(GidLayout layout) { return layout == GidLayout::humble ? 24 : 16; }

struct NodeEntities {
  std::string ns;    // the node's namespace, "/mri"
  std::string name;  // "mapping"
  std::vector<Guid> readers, writers;
};

struct ParticipantEntities {
  Guid participant{};
  std::vector<NodeEntities> nodes;
};

// The DDS names ROS 2 uses: the topic (outside the rt/ convention) and the type.
inline constexpr const char* kRosDiscoveryTopic = "ros_discovery_info";
inline constexpr const char* kParticipantEntitiesInfoType = "rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_";

// The sample as XCDR1 little endian, with its 4-byte encapsulation header.
std::vector<std::uint8_t> participant_entities_info_cdr(const ParticipantEntities& info, GidLayout layout);
// Back from those bytes; false on anything malformed (truncated, a length past the end, a string
// without its terminating zero, a GID whose padding is not zero).
bool parse_participant_entities_info_cdr(const std::vector<std::uint8_t>& cdr, GidLayout layout, ParticipantEntities& out);

}  // namespace mri::dds
