#include "dds/participant.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <sys/stat.h>

#include "log/log.hpp"

#include <set>

namespace mri::dds {

using namespace eprosima::fastdds::dds;

void load_profiles(const std::string& path) {
  static std::mutex mutex;
  static std::set<std::string> loaded;
  std::lock_guard<std::mutex> lock(mutex);
  if (loaded.count(path)) return;
  if (path.empty()) throw DdsError("no QoS profile file: set dds.qos_file or MRI_QOS_FILE");
  if (DomainParticipantFactory::get_instance()->load_XML_profiles_file(path) != ReturnCode_t::RETCODE_OK)
    throw DdsError("cannot load QoS profiles from '" + path + "' (missing file or invalid Fast DDS XML)");
  loaded.insert(path);
}

// DDS Security from the files make-pki.sh writes: authentication (PKI-DH), access control
// (signed governance and permissions), encryption (AES-GCM-GMAC).
void Participant::enable_security(DomainParticipantQos& qos, const std::string& identity) const {
  const std::string dir = config_.security_dir;
  auto file = [&](const std::string& f) {
    const std::string path = dir + "/" + f;
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0)
      throw DdsError("DDS Security is on (" + dir + ") but " + path + " is missing: make it with deploy/security/make-pki.sh " +
                     dir + " " + identity);
    return "file://" + path;
  };
  auto& props = qos.properties().properties();
  props.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", file("ca.cert.pem"));
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", file(identity + ".cert.pem"));
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", file(identity + ".key.pem"));
  props.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca", file("ca.cert.pem"));
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", file("governance.p7s"));
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions", file(identity + ".permissions.p7s"));
  props.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
  log::info("DDS Security on: identity ", identity, ", material in ", dir);
}

Participant::Participant(const DdsConfig& config, const std::string& name, Counters* counters,
                         DomainParticipantListener* listener)
    : config_(config), counters_(counters) {
  load_profiles(config_.resolved_qos_file());
  auto* factory = DomainParticipantFactory::get_instance();
  DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(config_.participant_profile, qos) != ReturnCode_t::RETCODE_OK)
    throw DdsError("no participant profile '" + config_.participant_profile + "' in " + config_.resolved_qos_file());
  qos.name(name);
  if (!config_.security_dir.empty()) enable_security(qos, config_.security_identity.empty() ? name : config_.security_identity);
  // The listener is for discovery; data_on_readers stays off, or it would pre-empt every reader's
  // on_data_available.
  StatusMask mask = StatusMask::all();
  mask >> StatusMask::data_on_readers();
  participant_ = factory->create_participant(static_cast<DomainId_t>(config_.domain_id), qos, listener,
                                             listener ? mask : StatusMask::none());
  if (!participant_) throw DdsError("cannot create DDS participant '" + name + "' on domain " + std::to_string(config_.domain_id));
  publisher_ = participant_->create_publisher(PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(SUBSCRIBER_QOS_DEFAULT);
  if (!publisher_ || !subscriber_) {
    participant_->delete_contained_entities();
    factory->delete_participant(participant_);
    throw DdsError("cannot create publisher/subscriber for '" + name + "'");
  }
}

Participant::~Participant() {
  if (!participant_) return;
  participant_->delete_contained_entities();
  DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

Topic* Participant::topic(const std::string& wire_name, TypeSupport type) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = topics_.find(wire_name);
  if (it != topics_.end()) {
    if (it->second->get_type_name() != type.get_type_name())
      throw DdsError("topic '" + wire_name + "' is already used with type " + it->second->get_type_name() +
                     ", not " + type.get_type_name());
    return it->second;
  }
  if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK)
    throw DdsError("cannot register type " + type.get_type_name());
  Topic* topic = participant_->create_topic(wire_name, type.get_type_name(), TOPIC_QOS_DEFAULT);
  if (!topic) throw DdsError("cannot create topic '" + wire_name + "'");
  topics_[wire_name] = topic;
  return topic;
}

DataWriterQos Participant::writer_qos(QosProfile profile) const {
  DataWriterQos qos;
  if (publisher_->get_datawriter_qos_from_profile(profile_name(profile), qos) != ReturnCode_t::RETCODE_OK)
    throw DdsError(std::string("no data_writer profile '") + profile_name(profile) + "' in " + config_.resolved_qos_file());
  return qos;
}

DataReaderQos Participant::reader_qos(QosProfile profile) const {
  DataReaderQos qos;
  if (subscriber_->get_datareader_qos_from_profile(profile_name(profile), qos) != ReturnCode_t::RETCODE_OK)
    throw DdsError(std::string("no data_reader profile '") + profile_name(profile) + "' in " + config_.resolved_qos_file());
  return qos;
}

}  // namespace mri::dds
