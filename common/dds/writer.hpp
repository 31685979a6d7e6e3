// Typed RAII DDS writer for one topic of topics.hpp.
#pragma once

#include "dds/endpoint.hpp"
#include "dds/topics.hpp"

namespace mri::dds {

template <class Msg>
class Writer : public WriterBase {
 public:
  Writer(Participant& participant, const TopicDef<Msg>& topic)
      : WriterBase(participant, participant.wire_name(topic.name),
                   eprosima::fastdds::dds::TypeSupport(make_topic_type<Msg>()),
                   participant.writer_qos(topic.profile)) {}
  // For topics whose name is only known at run time (tools, tests).
  Writer(Participant& participant, const std::string& relative_name, QosProfile profile)
      : WriterBase(participant, participant.wire_name(relative_name),
                   eprosima::fastdds::dds::TypeSupport(make_topic_type<Msg>()),
                   participant.writer_qos(profile)) {}

  bool write(const Msg& sample) { return write_untyped(const_cast<Msg*>(&sample)); }
};

}  // namespace mri::dds
