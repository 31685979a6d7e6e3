#include "dds/raw.hpp"

#include <cstring>

#include "dds/topics.hpp"

namespace mri::dds {

using eprosima::fastdds::dds::TypeSupport;
using eprosima::fastrtps::rtps::SerializedPayload_t;

RawType::RawType(const std::string& dds_type_name, std::uint32_t max_size, std::function<eprosima::fastdds::dds::TopicDataType*()> real) {
  setName(dds_type_name.c_str());
  // A type with a shared bound is bounded here too, so that raw endpoints (the recorder, the player,
  // the bridge) take the same data-sharing path as the typed ones.
  bound_ = shared_bound_bytes(dds_type_name.c_str());
  m_typeSize = bound_ > 0 ? bound_ : max_size;
  m_isGetKeyDefined = false;
  if (real) {
    std::unique_ptr<eprosima::fastdds::dds::TopicDataType> t(real());
    if (t && t->m_isGetKeyDefined) {
      real_ = std::move(t);
      m_isGetKeyDefined = true;
    }
  }
}

bool reads_as(eprosima::fastdds::dds::TopicDataType& type, const std::vector<std::uint8_t>& bytes,
              const std::function<bool(void*)>& with) {
  if (bytes.size() < 4) return false;
  SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
  std::memcpy(payload.data, bytes.data(), bytes.size());
  payload.length = static_cast<std::uint32_t>(bytes.size());
  void* sample = type.createData();
  bool ok = false;
  try {
    ok = type.deserialize(&payload, sample) && (!with || with(sample));
  } catch (...) {  // generated types throw on a truncated buffer
    ok = false;
  }
  type.deleteData(sample);
  return ok;
}

bool RawType::getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle, bool force_md5) {
  if (!real_) return false;
  // The key is a field of the sample: read the bytes as the generated type, and ask it.
  return reads_as(*real_, static_cast<RawSample*>(data)->bytes,
                  [&](void* sample) { return real_->getKey(sample, handle, force_md5); });
}

bool RawType::serialize(void* data, SerializedPayload_t* payload) {
  const RawSample& s = *static_cast<const RawSample*>(data);
  if (s.bytes.size() < 4 || s.bytes.size() > payload->max_size) return false;
  std::memcpy(payload->data, s.bytes.data(), s.bytes.size());
  payload->length = static_cast<std::uint32_t>(s.bytes.size());
  // The encapsulation header's second byte: 0x00 big endian, 0x01 little endian (CDR, PL_CDR).
  payload->encapsulation = (s.bytes[1] & 1) ? CDR_LE : CDR_BE;
  return true;
}

bool RawType::deserialize(SerializedPayload_t* payload, void* data) {
  RawSample& s = *static_cast<RawSample*>(data);
  s.bytes.assign(payload->data, payload->data + payload->length);
  return true;
}

std::function<std::uint32_t()> RawType::getSerializedSizeProvider(void* data) {
  const auto n = static_cast<std::uint32_t>(static_cast<const RawSample*>(data)->bytes.size());
  return [n] { return n; };
}

namespace {
// Every sample that arrived, to the callback, one at a time.
ReaderBase::DataPump raw_pump(RawReader::Callback cb) {
  return [cb = std::move(cb)](ReaderBase& self) {
    RawSample sample;
    eprosima::fastdds::dds::SampleInfo info;
    while (self.take_untyped(&sample, &info)) cb(sample, info);
  };
}

template <class Msg>
TopicRow row(const TopicDef<Msg>& def) {
  SizedType<typename PubSubTypeOf<Msg>::type> t;
  return TopicRow{def.name, t.getName(), def.profile, t.m_typeSize, [] { return make_topic_type<Msg>(); }};
}
}  // namespace

const std::vector<TopicRow>& pipeline_topics() {
  namespace t = topics;
  static const std::vector<TopicRow> rows{
      row(t::robot_points),    row(t::headset_points), row(t::map_local),       row(t::robot_odometry), row(t::control_state),
      row(t::headset_pose),    row(t::sim_ground_truth), row(t::sim_events),    row(t::headset_force),  row(t::control_setpoint),
      row(t::planning_goal),   row(t::control_mode),   row(t::planning_path),   row(t::planning_status), row(t::map_command),
      row(t::map_voxels),      row(t::map_mesh),       row(t::map_mesh_marker), row(t::map_octomap),     row(t::diagnostics)};
  return rows;
}

const TopicRow* pipeline_topic(const std::string& name) {
  for (const TopicRow& r : pipeline_topics())
    if (name == r.name) return &r;
  return nullptr;
}

RawWriter::RawWriter(Participant& participant, const TopicRow& topic, const eprosima::fastdds::dds::DataWriterQos& qos)
    : WriterBase(participant, participant.wire_name(topic.name), TypeSupport(new RawType(topic.dds_type, topic.type_size, topic.make_type)), qos) {}

RawWriter::RawWriter(Participant& participant, const std::string& wire_name, const std::string& dds_type, std::uint32_t type_size,
                     const eprosima::fastdds::dds::DataWriterQos& qos)
    : WriterBase(participant, wire_name, TypeSupport(new RawType(dds_type, type_size, [&dds_type]() -> eprosima::fastdds::dds::TopicDataType* {
                   for (const TopicRow& r : pipeline_topics())
                     if (r.dds_type == dds_type) return r.make_type();
                   return nullptr;
                 })),
                 qos) {}

RawReader::RawReader(Participant& participant, const TopicRow& topic, const eprosima::fastdds::dds::DataReaderQos& qos, Callback on_sample,
                     ReaderEvents events)
    : ReaderBase(participant, participant.wire_name(topic.name), TypeSupport(new RawType(topic.dds_type, topic.type_size, topic.make_type)), qos,
                 raw_pump(std::move(on_sample)), std::move(events)) {}

RawReader::RawReader(Participant& participant, const std::string& wire_name, const std::string& dds_type, std::uint32_t type_size,
                     const eprosima::fastdds::dds::DataReaderQos& qos, Callback on_sample)
    : ReaderBase(participant, wire_name, TypeSupport(new RawType(dds_type, type_size)), qos, raw_pump(std::move(on_sample)), {}) {}

}  // namespace mri::dds
