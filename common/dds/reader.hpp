// Typed RAII DDS reader for one topic of topics.hpp, in callback or take style.
#pragma once

#include <optional>

#include "dds/endpoint.hpp"
#include "dds/topics.hpp"

namespace mri::dds {

template <class Msg>
class Reader : public ReaderBase {
 public:
  using Callback = std::function<void(const Msg&, const eprosima::fastdds::dds::SampleInfo&)>;

  // Callback style: on_sample runs on a DDS thread for every valid sample, one at a time.
  Reader(Participant& participant, const TopicDef<Msg>& topic, Callback on_sample, ReaderEvents events = {})
      : ReaderBase(participant, participant.wire_name(topic.name), type_support(),
                   participant.reader_qos(topic.profile), pump(std::move(on_sample)), std::move(events)) {}
  // Take style: samples wait in the reader until take() or take_all().
  Reader(Participant& participant, const TopicDef<Msg>& topic, ReaderEvents events = {})
      : ReaderBase(participant, participant.wire_name(topic.name), type_support(),
                   participant.reader_qos(topic.profile), nullptr, std::move(events)) {}
  // For topics whose name is only known at run time (tools, tests).
  Reader(Participant& participant, const std::string& relative_name, QosProfile profile, Callback on_sample,
         ReaderEvents events = {})
      : ReaderBase(participant, participant.wire_name(relative_name), type_support(),
                   participant.reader_qos(profile), pump(std::move(on_sample)), std::move(events)) {}

  std::optional<Msg> take() {
    Msg sample;
    if (take_untyped(&sample)) return sample;
    return std::nullopt;
  }
  std::vector<Msg> take_all() {
    std::vector<Msg> out;
    Msg sample;
    while (take_untyped(&sample)) out.push_back(sample);
    return out;
  }

 private:
  static eprosima::fastdds::dds::TypeSupport type_support() {
    return eprosima::fastdds::dds::TypeSupport(make_topic_type<Msg>());
  }
  static DataPump pump(Callback on_sample) {
    if (!on_sample) return nullptr;
    return [cb = std::move(on_sample)](ReaderBase& self) {
      Msg sample;
      eprosima::fastdds::dds::SampleInfo info;
      while (self.take_untyped(&sample, &info)) cb(sample, info);
    };
  }
};

}  // namespace mri::dds
