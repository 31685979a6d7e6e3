#include "dds/participant.hpp"
#include "dds/raw.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <sys/stat.h>

#include "log/log.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <vector>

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
// for good; the missing line is where that shows. Fast DDS can also report a peer discovered whose
// handshake it never finishes: it never reports it authorized, and none of its readers and writers
// ever shows up. audit() names such a pair, and an endpoint a remote never matched, once each with
// a counter, and says which of them to make anew.
class AuthenticationLog : public DomainParticipantListener {
 public:
  static constexpr double silent_after_s = 5.0;
  explicit AuthenticationLog(Counters* counters) : counters_(counters) {}
  void onParticipantAuthentication(DomainParticipant*, eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override {
    if (info.status == eprosima::fastrtps::rtps::ParticipantAuthenticationInfo::AUTHORIZED_PARTICIPANT) {
      if (counters_) counters_->increment("security.authenticated");
      std::lock_guard<std::mutex> lock(mutex_);
      authorized_.insert(info.guid.guidPrefix);
      return;
    }
    std::ostringstream guid;
    guid << info.guid.guidPrefix;
    log::error("DDS Security: participant ", guid.str(), " failed authentication; no data flows to or from it");
    if (counters_) counters_->increment("security.authentication_failed");
  }
  void on_participant_discovery(DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERY_STATUS;
    const auto prefix = info.info.m_guid.guidPrefix;
    std::lock_guard<std::mutex> lock(mutex_);
    if (info.status == Status::DISCOVERED_PARTICIPANT) {
      log::info("DDS Security: authenticated ", info.info.m_participantName.to_string());
      Peer& peer = peers_[prefix];
      peer.name = info.info.m_participantName.to_string();
      peer.since = std::chrono::steady_clock::now();
    } else if (info.status == Status::REMOVED_PARTICIPANT || info.status == Status::DROPPED_PARTICIPANT) {
      peers_.erase(prefix);
    }
  }
  void on_subscriber_discovery(DomainParticipant*, eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::ReaderDiscoveryInfo::DISCOVERY_STATUS;
    const bool gone = info.status == Status::REMOVED_READER;
    endpoint_seen(info.info.guid(), false, info.info.topicName().to_string(), info.info.typeName().to_string(), gone);
  }
  void on_publisher_discovery(DomainParticipant*, eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::WriterDiscoveryInfo::DISCOVERY_STATUS;
    const bool gone = info.status == Status::REMOVED_WRITER;
    endpoint_seen(info.info.guid(), true, info.info.topicName().to_string(), info.info.typeName().to_string(), gone);
  }
  // Logs what is silent; true when this participant should rejoin the domain: a peer is silent and
  // this one has the smaller GUID prefix (the two sides of a pair decide alike, so one of them
  // rejoins), or a peer has been silent three times as long (the other side did nothing).
  // remake: the local endpoints to make anew, each with a remote it has not matched for 5 s (a
  // reader) or 15 s (a writer: the reader's side goes first), at most max_remakes times each.
  bool audit(std::chrono::steady_clock::time_point now, const eprosima::fastrtps::rtps::GuidPrefix_t& own,
             const std::map<const void*, Participant::WatchedEndpoint>& locals, std::vector<const void*>& remake) {
    std::lock_guard<std::mutex> lock(mutex_);
    bool rejoin = false;
    for (const auto& [prefix, peer] : peers_) {
      if (!silent(prefix, peer)) continue;
      const double waited_s = std::chrono::duration<double>(now - peer.since).count();
      if ((waited_s >= silent_after_s && own < prefix) || waited_s >= 3 * silent_after_s) rejoin = true;
    }
    for (const auto& [handle, remote] : remotes_) {
      if (!peers_.count(remote.prefix)) continue;  // this participant's own, or one not authenticated
      for (const auto& [local, watched] : locals) {
        if (watched.reader != remote.writer || watched.topic != remote.topic || watched.type != remote.type) continue;
        auto made = remade_.find(local);
        const auto since = made == remade_.end() ? remote.since : std::max(remote.since, made->second.at);
        const double waited_s = std::chrono::duration<double>(now - since).count();
        const auto key = std::make_pair(local, handle);
        const bool matched = watched.matched(handle);
        if (matched) {
          if (unmatched_.erase(key))
            log::info("DDS Security: ", watched.topic, ": ", watched.reader ? "reader" : "writer", " matched the ",
                      remote.writer ? "writer" : "reader", " of ", peer_name(remote.prefix), " after ", std::round(waited_s), " s");
          continue;
        }
        const bool stuck = waited_s >= (watched.reader ? 1 : 3) * silent_after_s;
        const int times = made == remade_.end() ? 0 : made->second.times;
        if (stuck && times < max_remakes && std::find(remake.begin(), remake.end(), local) == remake.end()) {
          remake.push_back(local);
          remade_[local] = Remade{now, times + 1};
          log::warn("DDS Security: ", watched.topic, ": making this ", watched.reader ? "reader" : "writer",
                    " anew, so that it matches the ", remote.writer ? "writer" : "reader", " of ", peer_name(remote.prefix),
                    " afresh (", times + 1, " of at most ", max_remakes, ")");
          if (counters_) counters_->increment("security.remade_endpoints");
        }
        if (waited_s < silent_after_s || unmatched_.count(key)) continue;
        unmatched_.insert(key);
        log::error("DDS Security: ", watched.topic, ": the ", remote.writer ? "writer" : "reader", " of ", peer_name(remote.prefix),
                   " was discovered ", std::round(waited_s), " s ago, but this ", watched.reader ? "reader" : "writer",
                   " has not matched it: no samples flow between the two");
        if (counters_) counters_->increment("security.unmatched_endpoints");
      }
    }
    for (auto& [prefix, peer] : peers_) {
      const double waited_s = std::chrono::duration<double>(now - peer.since).count();
      if (!silent(prefix, peer) || peer.reported || waited_s < silent_after_s) continue;
      peer.reported = true;
      log::error("DDS Security: ", peer.name, " was discovered ", std::round(waited_s), " s ago, but Fast DDS never reported its "
                 "authorization and none of its readers or writers has been discovered: no data flows between it and this process");
      if (counters_) counters_->increment("security.silent_peers");
    }
    return rejoin;
  }
  // Forgets every remote: the participant is about to be made anew.
  void reset() {
    std::lock_guard<std::mutex> lock(mutex_);
    peers_.clear();
    remotes_.clear();
    unmatched_.clear();
    authorized_.clear();
    remade_.clear();
  }

 private:
  struct Peer {
    std::string name;
    std::chrono::steady_clock::time_point since;
    int endpoints = 0;
    bool reported = false;
  };
  // A pair whose handshake Fast DDS did not finish: the peer was reported discovered, but never
  // authorized, and none of its endpoints came. (A peer without endpoints, such as `mri topic list`,
  // is authorized.)
  bool silent(const eprosima::fastrtps::rtps::GuidPrefix_t& prefix, const Peer& peer) const {
    return peer.endpoints == 0 && !authorized_.count(prefix);
  }
  struct Remote {
    bool writer = false;
    std::string topic, type;
    eprosima::fastrtps::rtps::GuidPrefix_t prefix;
    std::chrono::steady_clock::time_point since;
  };
  void endpoint_seen(const eprosima::fastrtps::rtps::GUID_t& guid, bool writer, std::string topic, std::string type, bool gone) {
    std::lock_guard<std::mutex> lock(mutex_);
    const eprosima::fastrtps::rtps::InstanceHandle_t handle(guid);
    if (gone) {
      remotes_.erase(handle);
      return;
    }
    if (!remotes_.count(handle))
      remotes_[handle] = Remote{writer, std::move(topic), std::move(type), guid.guidPrefix, std::chrono::steady_clock::now()};
    auto it = peers_.find(guid.guidPrefix);
    if (it == peers_.end()) return;
    if (it->second.endpoints++ == 0 && it->second.reported)
      log::info("DDS Security: ", it->second.name, "'s readers and writers are discovered after all");
  }
  std::string peer_name(const eprosima::fastrtps::rtps::GuidPrefix_t& prefix) const {
    auto it = peers_.find(prefix);
    return it == peers_.end() ? std::string("a participant that left") : it->second.name;
  }
  Counters* counters_;
  std::mutex mutex_;
  std::map<eprosima::fastrtps::rtps::GuidPrefix_t, Peer> peers_;
  std::map<eprosima::fastrtps::rtps::InstanceHandle_t, Remote> remotes_;
  std::set<std::pair<const void*, eprosima::fastrtps::rtps::InstanceHandle_t>> unmatched_;
  std::set<eprosima::fastrtps::rtps::GuidPrefix_t> authorized_;
  struct Remade {
    std::chrono::steady_clock::time_point at;
    int times = 0;
  };
  static constexpr int max_remakes = 3;
  std::map<const void*, Remade> remade_;
};

bool file_exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

}  // namespace

bool uses_shared_memory(const DomainParticipantQos& qos) {
  if (qos.transport().use_builtin_transports) return true;
  for (const auto& t : qos.transport().user_transports)
    if (std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(t)) return true;
  return false;
}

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
    : config_(config), counters_(counters), name_(name) {
  load_profiles(config_.resolved_qos_file());
  auto* factory = DomainParticipantFactory::get_instance();
  if (factory->get_participant_qos_from_profile(config_.participant_profile, qos_) != ReturnCode_t::RETCODE_OK)
    throw DdsError("no participant profile '" + config_.participant_profile + "' in " + config_.resolved_qos_file());
  qos_.name(name);
  // As rmw_fastrtps does: the ROS 2 graph lists a participant only with its security enclave in
  // USER_DATA ("enclave=/;" is ROS 2's default enclave).
  const std::string enclave = "enclave=/;";
  qos_.user_data().data_vec(std::vector<eprosima::fastrtps::rtps::octet>(enclave.begin(), enclave.end()));
  if (!config_.security_dir.empty()) {
    enable_security(qos_, config_.security_identity.empty() ? name : config_.security_identity);
    if (!listener) {
      // Discovery and authentication reach a participant's listener whatever its status mask; with
      // none, no entity's status falls through to it.
      own_listener_ = std::make_unique<AuthenticationLog>(counters_);
    }
  }
  // The listener is for discovery; data_on_readers stays off, or it would pre-empt every reader's
  // on_data_available.
  listener_ = listener ? listener : own_listener_.get();
  listener_mask_ = StatusMask::all();
  listener_mask_ >> StatusMask::data_on_readers();
  if (!listener) listener_mask_ = StatusMask::none();
  create_native();
  // The ROS node's name: [A-Za-z_][A-Za-z0-9_]*.
  for (char c : name) ros_node_ += (std::isalnum(static_cast<unsigned char>(c)) || c == '_') ? c : '_';
  if (ros_node_.empty() || std::isdigit(static_cast<unsigned char>(ros_node_[0]))) ros_node_ = "_" + ros_node_;
  if (config_.ros_graph) graph_thread_ = std::thread([this] { graph_loop(); });
  if (own_listener_) {
    auto* audited = static_cast<AuthenticationLog*>(own_listener_.get());
    audit_thread_ = std::thread([this, audited] {
      std::unique_lock<std::mutex> lock(audit_mutex_);
      while (!audit_cv_.wait_for(lock, std::chrono::seconds(1), [this] { return stopping_; })) {
        bool silent = false;
        std::vector<const void*> remake;
        {
          // Held throughout: an endpoint's destructor unwatches it under this lock, so none goes away mid-audit.
          std::lock_guard<std::mutex> watched(watched_mutex_);
          silent = audited->audit(std::chrono::steady_clock::now(), participant_->guid().guidPrefix, watched_, remake);
        }
        try {
          if (!silent)
            for (const void* endpoint : remake) this->remake(endpoint);
          if (silent && rejoins_ < max_rejoins) {
            ++rejoins_;
            log::warn("DDS Security: leaving the domain and joining it again as a new participant, so that the silent pair "
                      "authenticates anew (", rejoins_, " of at most ", max_rejoins, ")");
            if (counters_) counters_->increment("security.rejoins");
            rejoin();
          }
        } catch (const std::exception& e) {
          // No participant to audit any more: the endpoints stay silent, their write errors count it.
          log::error("DDS Security: could not join the domain again: ", e.what(), "; this process is off the domain");
          if (counters_) counters_->increment("security.rejoin_failed");
          return;
        }
      }
    });
  }
}

void Participant::create_native() {
  auto* factory = DomainParticipantFactory::get_instance();
  DomainParticipantQos qos = qos_;
  // A participant that takes over the shared-memory ports of one killed a moment ago finds them
  // "not healthy" (the dead listener was waiting), removes and recreates them, while the processes
  // that were sending to the dead one keep the old segment mapped: they go on writing into it, and
  // the restarted process never hears from them (Fast DDS 2.9). So a participant on shared memory
  // takes the first participant id whose ports no process has made yet; a killed process's ports
  // stay taken until `mri shm clean` finds nothing mapping them.
  const bool pick_id = uses_shared_memory(qos) && qos.wire_protocol().participant_id < 0;
  for (int attempt = 0, first = 0; attempt < 4 && !participant_; ++attempt) {
    if (pick_id) {
      const int id = fresh_participant_id(config_.domain_id, qos.wire_protocol().port, "/dev/shm", first);
      if (id < 0) break;
      qos.wire_protocol().participant_id = id;
      first = id + 1;  // if another process took it meanwhile, the next one
    }
    participant_ = factory->create_participant(static_cast<DomainId_t>(config_.domain_id), qos, listener_, listener_mask_);
    if (!pick_id) break;
  }
  if (!participant_ && pick_id) {  // no fresh id left (or all taken meanwhile): Fast DDS's own choice
    qos.wire_protocol().participant_id = -1;
    participant_ = factory->create_participant(static_cast<DomainId_t>(config_.domain_id), qos, listener_, listener_mask_);
  }
  if (!participant_) throw DdsError("cannot create DDS participant '" + name_ + "' on domain " + std::to_string(config_.domain_id));
  publisher_ = participant_->create_publisher(PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(SUBSCRIBER_QOS_DEFAULT);
  if (!publisher_ || !subscriber_) {
    participant_->delete_contained_entities();
    factory->delete_participant(participant_);
    participant_ = nullptr;
    throw DdsError("cannot create publisher/subscriber for '" + name_ + "'");
  }
}

void Participant::remake(const void* endpoint) {
  std::unique_lock<std::shared_mutex> entities(entities_mutex_);
  std::lock_guard<std::mutex> watched(watched_mutex_);
  auto it = watched_.find(endpoint);  // gone meanwhile: nothing to do
  if (it == watched_.end() || !it->second.detach || !it->second.attach) return;
  it->second.detach();
  it->second.attach();
  graph_changed();
}

void Participant::rejoin() {
  std::unique_lock<std::shared_mutex> entities(entities_mutex_);
  std::lock_guard<std::mutex> watched(watched_mutex_);
  for (auto& [endpoint, w] : watched_)
    if (w.detach) w.detach();
  participant_->delete_contained_entities();
  DomainParticipantFactory::get_instance()->delete_participant(participant_);
  participant_ = nullptr;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    topics_.clear();
  }
  if (own_listener_) static_cast<AuthenticationLog*>(own_listener_.get())->reset();
  create_native();
  for (auto& [endpoint, w] : watched_)
    if (w.attach) w.attach();
  graph_changed();
}

Participant::~Participant() {
  if (graph_thread_.joinable()) {
    {
      std::lock_guard<std::mutex> lock(graph_mutex_);
      graph_stop_ = true;
    }
    graph_cv_.notify_all();
    graph_thread_.join();
  }
  graph_writer_.reset();
  if (audit_thread_.joinable()) {
    {
      std::lock_guard<std::mutex> lock(audit_mutex_);
      stopping_ = true;
    }
    audit_cv_.notify_all();
    audit_thread_.join();
  }
  if (!participant_) return;
  participant_->delete_contained_entities();
  DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

void Participant::watch(const void* endpoint, WatchedEndpoint watched) {
  {
    std::lock_guard<std::mutex> lock(watched_mutex_);
    watched_[endpoint] = std::move(watched);
  }
  graph_changed();
}

void Participant::unwatch(const void* endpoint) {
  {
    std::lock_guard<std::mutex> lock(watched_mutex_);
    watched_.erase(endpoint);
  }
  graph_changed();
}

void Participant::graph_changed() {
  {
    std::lock_guard<std::mutex> lock(graph_mutex_);
    graph_dirty_ = true;
  }
  graph_cv_.notify_all();
}

namespace {
Guid to_guid(const eprosima::fastrtps::rtps::GUID_t& g) {
  Guid out{};
  std::copy(g.guidPrefix.value, g.guidPrefix.value + 12, out.begin());
  std::copy(g.entityId.value, g.entityId.value + 4, out.begin() + 12);
  return out;
}
}  // namespace

ParticipantEntities Participant::ros_entities() {
  ParticipantEntities e;
  {
    auto entities = entities_lock();
    eprosima::fastrtps::rtps::GUID_t p;
    p.guidPrefix = participant_->guid().guidPrefix;
    p.entityId = eprosima::fastrtps::rtps::c_EntityId_RTPSParticipant;
    e.participant = to_guid(p);
  }
  NodeEntities node;
  node.ns = config_.ns;
  node.name = ros_node_;
  std::lock_guard<std::mutex> lock(watched_mutex_);
  for (const auto& [endpoint, w] : watched_) {
    if (w.topic == kRosDiscoveryTopic || !w.guid) continue;  // the participant's, not the node's
    eprosima::fastrtps::rtps::GUID_t g;
    if (!w.guid(g)) continue;
    (w.reader ? node.readers : node.writers).push_back(to_guid(g));
  }
  e.nodes.push_back(std::move(node));
  return e;
}

void Participant::graph_loop() {
  const GidLayout layout = config_.ros_distro == "humble" || config_.ros_distro == "iron" ? GidLayout::humble : GidLayout::jazzy;
  std::unique_lock<std::mutex> lock(graph_mutex_);
  while (!graph_stop_) {
    graph_cv_.wait(lock, [this] { return graph_stop_ || graph_dirty_; });
    if (graph_stop_) break;
    // Endpoints come in bursts at start: one sample for the burst.
    graph_cv_.wait_for(lock, std::chrono::milliseconds(20), [this] { return graph_stop_; });
    if (graph_stop_) break;
    graph_dirty_ = false;
    lock.unlock();
    try {
      if (!graph_writer_) {
        DataWriterQos q = DATAWRITER_QOS_DEFAULT;
        q.reliability().kind = RELIABLE_RELIABILITY_QOS;
        q.durability().kind = TRANSIENT_LOCAL_DURABILITY_QOS;
        q.history().kind = KEEP_LAST_HISTORY_QOS;
        q.history().depth = 1;
        graph_writer_ = std::make_unique<RawWriter>(*this, kRosDiscoveryTopic, kParticipantEntitiesInfoType, 4096, q);
      }
      graph_writer_->write(RawSample{participant_entities_info_cdr(ros_entities(), layout)});
    } catch (const std::exception& ex) {
      log::warn("ros_discovery_info: ", ex.what());
    }
    lock.lock();
  }
}

Topic* Participant::topic(const std::string& wire_name, TypeSupport type) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = topics_.find(wire_name);
  // A participant holds one type support per type name: endpoints of one topic (and of one type)
  // in one participant are either all typed or all raw (dds/raw.hpp).
  const bool raw = dynamic_cast<const RawType*>(type.get()) != nullptr;
  auto kind = raw_types_.find(type.get_type_name());
  if (kind != raw_types_.end() && kind->second != raw)
    throw DdsError("type " + type.get_type_name() + " is already carried " + (kind->second ? "raw" : "typed") + " by participant '" + name_ +
                   "'; use another participant for its " + (raw ? "raw" : "typed") + " endpoints");
  if (it != topics_.end()) {
    if (it->second->get_type_name() != type.get_type_name())
      throw DdsError("topic '" + wire_name + "' is already used with type " + it->second->get_type_name() +
                     ", not " + type.get_type_name());
    return it->second;
  }
  raw_types_[type.get_type_name()] = raw;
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
  if (!uses_shared_memory(qos_)) qos.data_sharing().off();
  return qos;
}

DataReaderQos Participant::reader_qos(QosProfile profile) const {
  DataReaderQos qos;
  if (subscriber_->get_datareader_qos_from_profile(profile_name(profile), qos) != ReturnCode_t::RETCODE_OK)
    throw DdsError(std::string("no data_reader profile '") + profile_name(profile) + "' in " + config_.resolved_qos_file());
  if (!uses_shared_memory(qos_)) qos.data_sharing().off();
  return qos;
}

}  // namespace mri::dds
