#include "dds/participant.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <sys/stat.h>

#include "log/log.hpp"

#include <set>
#include <sstream>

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

namespace {

// Every remote participant's authentication, as a log line with its name and a counter. Fast DDS
// reports a secured participant as discovered only once it has authenticated, so the discovery is
// where the name is known. A handshake Fast DDS gives up on leaves two processes deaf to each other
// for good; the missing line is where that shows.
class AuthenticationLog : public DomainParticipantListener {
 public:
  explicit AuthenticationLog(Counters* counters) : counters_(counters) {}
  void onParticipantAuthentication(DomainParticipant*, eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override {
    if (info.status == eprosima::fastrtps::rtps::ParticipantAuthenticationInfo::AUTHORIZED_PARTICIPANT) {
      if (counters_) counters_->increment("security.authenticated");
      return;
    }
    std::ostringstream guid;
    guid << info.guid.guidPrefix;
    log::error("DDS Security: participant ", guid.str(), " failed authentication; no data flows to or from it");
    if (counters_) counters_->increment("security.authentication_failed");
  }
  void on_participant_discovery(DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    if (info.status == eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT)
      log::info("DDS Security: authenticated ", info.info.m_participantName.to_string());
  }

 private:
  Counters* counters_;
};

bool file_exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

bool uses_shared_memory(const DomainParticipantQos& qos) {
  if (qos.transport().use_builtin_transports) return true;
  for (const auto& t : qos.transport().user_transports)
    if (std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(t)) return true;
  return false;
}

}  // namespace

int fresh_participant_id(int domain_id, const eprosima::fastrtps::rtps::PortParameters& ports, const std::string& shm_dir,
                         int first) {
  // Unicast ports of participant i: base + gain * domain + offset + participant gain * i. Fast DDS
  // keeps that many per domain; beyond it the ports run into the next domain's.
  const int per_domain = (static_cast<int>(ports.domainIDGain) - static_cast<int>(ports.offsetd3)) /
                         static_cast<int>(ports.participantIDGain);
  for (int id = std::max(0, first); id < per_domain; ++id) {
    const unsigned base = ports.portBase + ports.domainIDGain * static_cast<unsigned>(domain_id) +
                          ports.participantIDGain * static_cast<unsigned>(id);
    if (!file_exists(shm_dir + "/fastrtps_port" + std::to_string(base + ports.offsetd1)) &&
        !file_exists(shm_dir + "/fastrtps_port" + std::to_string(base + ports.offsetd3)))
      return id;
  }
  return -1;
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
  if (!config_.security_dir.empty()) {
    enable_security(qos, config_.security_identity.empty() ? name : config_.security_identity);
    if (!listener) {
      // Discovery and authentication reach a participant's listener whatever its status mask; with
      // none, no entity's status falls through to it.
      own_listener_ = std::make_unique<AuthenticationLog>(counters_);
    }
  }
  // The listener is for discovery; data_on_readers stays off, or it would pre-empt every reader's
  // on_data_available.
  StatusMask mask = StatusMask::all();
  mask >> StatusMask::data_on_readers();
  // A participant that takes over the shared-memory ports of one killed a moment ago finds them
  // "not healthy" (the dead listener was waiting), removes and recreates them, while the processes
  // that were sending to the dead one keep the old segment mapped: they go on writing into it, and
  // the restarted process never hears from them (Fast DDS 2.9). So a participant on shared memory
  // takes the first participant id whose ports no process has made yet; a killed process's ports
  // stay taken until `mri shm clean` finds nothing mapping them.
  DomainParticipantListener* const used_listener = listener ? listener : own_listener_.get();
  const bool pick_id = uses_shared_memory(qos) && qos.wire_protocol().participant_id < 0;
  for (int attempt = 0, first = 0; attempt < 4 && !participant_; ++attempt) {
    if (pick_id) {
      const int id = fresh_participant_id(config_.domain_id, qos.wire_protocol().port, "/dev/shm", first);
      if (id < 0) break;
      qos.wire_protocol().participant_id = id;
      first = id + 1;  // if another process took it meanwhile, the next one
    }
    participant_ = factory->create_participant(static_cast<DomainId_t>(config_.domain_id), qos, used_listener,
                                               listener ? mask : StatusMask::none());
    if (!pick_id) break;
  }
  if (!participant_ && pick_id) {  // no fresh id left (or all taken meanwhile): Fast DDS's own choice
    qos.wire_protocol().participant_id = -1;
    participant_ = factory->create_participant(static_cast<DomainId_t>(config_.domain_id), qos, used_listener,
                                               listener ? mask : StatusMask::none());
  }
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
