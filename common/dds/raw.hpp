// Samples as their serialized bytes, for what carries a topic without decoding it: the recorder,
// the player. RawType stands for a pipeline type by its DDS name (so it matches, and carries the
// same REP-2011 type hash); its sample is the CDR payload with its 4-byte encapsulation header,
// exactly as it came off the wire (what dds::to_cdr makes of a typed sample).
#pragma once

#include <fastdds/dds/topic/TopicDataType.hpp>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "dds/endpoint.hpp"
#include "dds/qos.hpp"

namespace mri::dds {

struct RawSample {
  std::vector<std::uint8_t> bytes;
};

class RawType final : public eprosima::fastdds::dds::TopicDataType {
 public:
  // max_size: the largest sample expected (the real type's typeSize); larger ones still pass, except
  // for a type with a shared bound (dds/shared_bound.hpp), which is its size. A keyed
  // type (ServiceStatus) needs its generated type to find a sample's key: `real` makes one.
  RawType(const std::string& dds_type_name, std::uint32_t max_size,
          std::function<eprosima::fastdds::dds::TopicDataType*()> real = {});
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override;
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override;
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override;
  void* createData() override { return new RawSample(); }
  void deleteData(void* data) override { delete static_cast<RawSample*>(data); }
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle, bool force_md5) override;
  bool is_bounded() const override { return bound_ > 0; }

 private:
  std::uint32_t bound_ = 0;  // shared_bound_bytes() of the type
  std::unique_ptr<eprosima::fastdds::dds::TopicDataType> real_;  // keyed types only
};

// Whether bytes (a CDR payload with its encapsulation header) read as one sample of type. with, when
// given, gets the decoded sample while it lives; its answer is the result then.
bool reads_as(eprosima::fastdds::dds::TopicDataType& type, const std::vector<std::uint8_t>& bytes,
              const std::function<bool(void* sample)>& with = {});

// One pipeline topic as the tools see it without its C++ type.
struct TopicRow {
  const char* name;      // relative: "robot/odometry"
  std::string dds_type;  // "nav_msgs::msg::dds_::Odometry_"
  QosProfile profile;
  std::uint32_t type_size;  // the generated type's typeSize
  std::function<eprosima::fastdds::dds::TopicDataType*()> make_type;  // the generated type
};
// Every topic of topics.hpp (not PX4's), in its order there.
const std::vector<TopicRow>& pipeline_topics();
const TopicRow* pipeline_topic(const std::string& relative_name);

class RawWriter : public WriterBase {
 public:
  RawWriter(Participant& participant, const TopicRow& topic, const eprosima::fastdds::dds::DataWriterQos& qos);
  // A topic known by its wire name and DDS type name only (a player of a recorded file).
  RawWriter(Participant& participant, const std::string& wire_name, const std::string& dds_type, std::uint32_t type_size,
            const eprosima::fastdds::dds::DataWriterQos& qos);
  bool write(const RawSample& sample) { return write_untyped(const_cast<RawSample*>(&sample)); }
};

class RawReader : public ReaderBase {
 public:
  using Callback = std::function<void(const RawSample&, const eprosima::fastdds::dds::SampleInfo&)>;
  RawReader(Participant& participant, const TopicRow& topic, const eprosima::fastdds::dds::DataReaderQos& qos, Callback on_sample,
            ReaderEvents events = {});
  // A topic known by its wire name and DDS type name only (ros_discovery_info, outside rt/).
  RawReader(Participant& participant, const std::string& wire_name, const std::string& dds_type, std::uint32_t type_size,
            const eprosima::fastdds::dds::DataReaderQos& qos, Callback on_sample);
};

}  // namespace mri::dds
