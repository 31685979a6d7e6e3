// One-way latency (median, p99) between two processes, through common/dds and through bare Fast DDS
// in the same run, for a control sample (Setpoint, reliable) and a 1 MB perception sample (SensorCloud,
// best effort). Ping-pong: one-way = round trip / 2. Both use the same XML profiles (transport and
// QoS) and the same type declaration, so the difference is the cost of the layer. For the cloud, two
// more baselines in the same run: bare Fast DDS with fastddsgen's own (unbounded) declaration, which
// goes by the transports in 64 KB fragments, and the same on a participant with shared memory alone
// (unfragmented: what the pipeline's large samples must at least match).
//   mri_bench_dds_latency [--control-samples N] [--cloud-samples N] [--domain ID]
#include <cstdlib>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <climits>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "goal.hpp"

using namespace eprosima::fastdds::dds;
namespace md = mri::dds;

namespace {

template <class Msg>
class Link {
 public:
  virtual ~Link() = default;
  virtual void send(const Msg& m) = 0;
  virtual bool wait_matched() = 0;
  std::function<void(const Msg&)> on_receive;
};

// Through common/dds.
template <class Msg>
class LayerLink final : public Link<Msg> {
 public:
  LayerLink(const md::DdsConfig& cfg, const std::string& out, const std::string& in, md::QosProfile profile)
      : participant_(cfg, "bench_layer"),
        writer_(participant_, out, profile),
        reader_(participant_, in, profile, [this](const Msg& m, const SampleInfo&) { this->on_receive(m); }) {}
  void send(const Msg& m) override { writer_.write(m); }
  bool wait_matched() override {
    return writer_.wait_for_matched(1, std::chrono::seconds(20)) && reader_.wait_for_matched(1, std::chrono::seconds(20));
  }

 private:
  md::Participant participant_;
  md::Writer<Msg> writer_;
  md::Reader<Msg> reader_;
};

// What is measured: the layer, or bare Fast DDS with the pipeline's type declaration (dds/types.hpp),
// with fastddsgen's own, or with fastddsgen's own on shared memory alone.
enum class Variant { layer, bare, bare_generated, bare_shm_only };
const char* variant_name(Variant v) {
  switch (v) {
    case Variant::layer: return "layer";
    case Variant::bare: return "bare";
    case Variant::bare_generated: return "generated";
    case Variant::bare_shm_only: return "shm_only";
  }
  return "layer";
}
Variant variant_from(const std::string& s) {
  for (Variant v : {Variant::layer, Variant::bare, Variant::bare_generated, Variant::bare_shm_only})
    if (s == variant_name(v)) return v;
  return Variant::layer;
}

// Bare Fast DDS, the same profiles, no layer.
template <class Msg>
class BareLink final : public Link<Msg>, public DataReaderListener {
 public:
  BareLink(const md::DdsConfig& cfg, const std::string& out, const std::string& in, md::QosProfile profile, Variant variant) {
    md::load_profiles(cfg.resolved_qos_file());
    auto* factory = DomainParticipantFactory::get_instance();
    DomainParticipantQos pq;
    factory->get_participant_qos_from_profile(cfg.participant_profile, pq);
    if (variant == Variant::bare_shm_only) {
      auto& ts = pq.transport().user_transports;
      ts.erase(std::remove_if(ts.begin(), ts.end(), [](const auto& t) {
                 return !std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(t);
               }),
               ts.end());
    }
    participant_ = factory->create_participant(cfg.domain_id, pq);
    TypeSupport type(variant == Variant::bare ? md::make_topic_type<Msg>() : new typename md::PubSubTypeOf<Msg>::type());
    type.register_type(participant_);
    Topic* out_topic = participant_->create_topic(md::wire_topic_name(cfg.ns, out), type.get_type_name(), TOPIC_QOS_DEFAULT);
    Topic* in_topic = participant_->create_topic(md::wire_topic_name(cfg.ns, in), type.get_type_name(), TOPIC_QOS_DEFAULT);
    Publisher* pub = participant_->create_publisher(PUBLISHER_QOS_DEFAULT);
    Subscriber* sub = participant_->create_subscriber(SUBSCRIBER_QOS_DEFAULT);
    DataWriterQos wq;
    pub->get_datawriter_qos_from_profile(md::profile_name(profile), wq);
    DataReaderQos rq;
    sub->get_datareader_qos_from_profile(md::profile_name(profile), rq);
    if (!md::uses_shared_memory(pq)) {  // as the layer does (dds/participant.hpp)
      wq.data_sharing().off();
      rq.data_sharing().off();
    }
    writer_ = pub->create_datawriter(out_topic, wq);
    reader_ = sub->create_datareader(in_topic, rq, this);
  }
  ~BareLink() override {
    reader_->set_listener(nullptr);
    participant_->delete_contained_entities();
    DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
  void send(const Msg& m) override { writer_->write(const_cast<Msg*>(&m)); }
  bool wait_matched() override {
    for (int i = 0; i < 2000; ++i) {
      PublicationMatchedStatus ps;
      SubscriptionMatchedStatus ss;
      writer_->get_publication_matched_status(ps);
      reader_->get_subscription_matched_status(ss);
      if (ps.current_count > 0 && ss.current_count > 0) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  }
  void on_data_available(DataReader* reader) override {
    SampleInfo info;
    while (reader->take_next_sample(&sample_, &info) == ReturnCode_t::RETCODE_OK)
      if (info.valid_data) this->on_receive(sample_);
  }

 private:
  DomainParticipant* participant_ = nullptr;
  DataWriter* writer_ = nullptr;
  DataReader* reader_ = nullptr;
  Msg sample_;
};

void fill(mri_msgs::msg::Setpoint&) {}
void fill(mri_msgs::msg::SensorCloud& c) { c.cloud().data().assign(1024 * 1024, 1); }

template <class Msg>
std::unique_ptr<Link<Msg>> make_link(Variant variant, const md::DdsConfig& cfg, bool echo, md::QosProfile profile) {
  const std::string a = "bench/ping", b = "bench/pong";
  if (variant != Variant::layer) return std::make_unique<BareLink<Msg>>(cfg, echo ? b : a, echo ? a : b, profile, variant);
  return std::make_unique<LayerLink<Msg>>(cfg, echo ? b : a, echo ? a : b, profile);
}

std::atomic<bool> g_stop{false};

template <class Msg>
int echo_main(Variant variant, const md::DdsConfig& cfg, md::QosProfile profile) {
  auto link = make_link<Msg>(variant, cfg, true, profile);
  link->on_receive = [&](const Msg& m) { link->send(m); };
  signal(SIGTERM, [](int) { g_stop = true; });
  while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  return 0;
}

struct Result {
  double median_us = 0, p99_us = 0;
  int lost = 0;
  std::size_t bytes = 0;
};

template <class Msg>
Result measure(Variant variant, const md::DdsConfig& cfg, md::QosProfile profile, const char* kind, int samples,
               const char* self) {
  const pid_t child = fork();
  if (child == 0) {
    const std::string domain = std::to_string(cfg.domain_id);
    if (cfg.security_dir.empty())
      execl(self, self, "--echo", variant_name(variant), kind, "--domain", domain.c_str(), static_cast<char*>(nullptr));
    else
      execl(self, self, "--echo", variant_name(variant), kind, "--domain", domain.c_str(), "--security", cfg.security_dir.c_str(),
            static_cast<char*>(nullptr));
    _exit(127);
  }
  Result r;
  {
    auto link = make_link<Msg>(variant, cfg, false, profile);
    std::mutex mutex;
    std::condition_variable cv;
    long got = -1;
    link->on_receive = [&](const Msg& m) {
      std::lock_guard<std::mutex> lock(mutex);
      got = std::stol(m.header().frame_id());
      cv.notify_all();
    };
    if (!link->wait_matched()) {
      std::fprintf(stderr, "echo process did not match\n");
      kill(child, SIGKILL);
      waitpid(child, nullptr, 0);
      return r;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    Msg msg;
    fill(msg);
    r.bytes = typename md::PubSubTypeOf<Msg>::type().getSerializedSizeProvider(&msg)();
    std::vector<double> one_way;
    const int warmup = samples / 10 + 5;
    for (int i = 0; i < samples + warmup; ++i) {
      msg.header().frame_id(std::to_string(i));
      const auto t0 = std::chrono::steady_clock::now();
      link->send(msg);
      std::unique_lock<std::mutex> lock(mutex);
      if (!cv.wait_for(lock, std::chrono::milliseconds(500), [&] { return got == i; })) {
        if (i >= warmup) ++r.lost;
        continue;
      }
      const double rtt = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
      if (i >= warmup) one_way.push_back(rtt / 2);
    }
    std::sort(one_way.begin(), one_way.end());
    if (!one_way.empty()) {
      r.median_us = one_way[one_way.size() / 2];
      r.p99_us = one_way[std::min(one_way.size() - 1, static_cast<std::size_t>(0.99 * static_cast<double>(one_way.size())))];
    }
  }
  kill(child, SIGTERM);
  waitpid(child, nullptr, 0);
  return r;
}

template <class Msg>
void compare(const char* label, const char* kind, md::QosProfile profile, int samples, const md::DdsConfig& cfg,
             const char* self) {
  const Result bare = measure<Msg>(Variant::bare, cfg, profile, kind, samples, self);
  const Result layer = measure<Msg>(Variant::layer, cfg, profile, kind, samples, self);
  std::printf("%-28s %9zu B  bare: median %8.1f us  p99 %8.1f us  lost %d\n", label, bare.bytes, bare.median_us,
              bare.p99_us, bare.lost);
  std::printf("%-28s %9zu B  mri:  median %8.1f us  p99 %8.1f us  lost %d\n", "", layer.bytes, layer.median_us,
              layer.p99_us, layer.lost);
  const double rm = bare.median_us > 0 ? layer.median_us / bare.median_us : 0;
  const double rp = bare.p99_us > 0 ? layer.p99_us / bare.p99_us : 0;
  std::printf("%-28s ratio mri/bare: median %.2f  p99 %.2f  (goal: median <= 1.20) %s\n", "", rm, rp,
              rm <= 1.2 ? "met" : "NOT met");
  mri::bench::goal("dds_latency", std::string(label) + ": the layer's median one-way latency",
                   mri::bench::fmt("%.1f us", layer.median_us), "<= 1.20 x bare Fast DDS",
                   mri::bench::fmt("bare %.1f us", bare.median_us), rm <= 1.2);
  std::printf("\n");
  std::fflush(stdout);
}

// The pipeline's large samples against the same sample declared as fastddsgen declares it, on the same
// participant profile (the transports: 64 KB fragments beside UDP) and on shared memory alone.
template <class Msg>
void compare_large(const char* label, const char* kind, md::QosProfile profile, int samples, const md::DdsConfig& cfg,
                   const char* self) {
  const Result layer = measure<Msg>(Variant::layer, cfg, profile, kind, samples, self);
  const Result generated = measure<Msg>(Variant::bare_generated, cfg, profile, kind, samples, self);
  const Result shm_only = measure<Msg>(Variant::bare_shm_only, cfg, profile, kind, samples, self);
  std::printf("%-28s %9zu B  mri:                             median %8.1f us  p99 %8.1f us  lost %d\n", label, layer.bytes,
              layer.median_us, layer.p99_us, layer.lost);
  std::printf("%-28s %9zu B  generated type, same transports: median %8.1f us  p99 %8.1f us  lost %d\n", "", generated.bytes,
              generated.median_us, generated.p99_us, generated.lost);
  std::printf("%-28s %9zu B  generated type, shared memory alone: median %8.1f us  p99 %8.1f us  lost %d\n\n", "",
              shm_only.bytes, shm_only.median_us, shm_only.p99_us, shm_only.lost);
  mri::bench::goal("dds_latency", std::string(label) + ": unfragmented, at least as fast as shared memory alone",
                   mri::bench::fmt("%.1f us", layer.median_us), "<= shared memory alone",
                   mri::bench::fmt("shared memory alone %.1f us", shm_only.median_us) +
                       mri::bench::fmt(" (generated type beside UDP %.1f us)", generated.median_us),
                   layer.median_us > 0 && layer.lost == 0 && layer.median_us <= shm_only.median_us);
  std::fflush(stdout);
}

// A path with DDS Security (authentication, access control, AES-GCM encryption of data and
// submessages) against the same path without, in the same run.
template <class T>
void compare_security(const char* label, const char* kind, md::QosProfile profile, int samples, md::DdsConfig cfg,
                      const std::string& security_dir, const char* self) {
  const Result plain = measure<T>(Variant::layer, cfg, profile, kind, samples, self);
  cfg.security_dir = security_dir;
  cfg.security_identity = "bench";
  const Result secure = measure<T>(Variant::layer, cfg, profile, kind, samples, self);
  std::printf("%-28s %9zu B  plain:    median %8.1f us  p99 %8.1f us  lost %d\n", label, plain.bytes,
              plain.median_us, plain.p99_us, plain.lost);
  std::printf("%-28s %9zu B  security: median %8.1f us  p99 %8.1f us  lost %d\n", "", secure.bytes, secure.median_us,
              secure.p99_us, secure.lost);
  std::printf("%-28s ratio security/plain: median %.2f  p99 %.2f\n\n", "", plain.median_us > 0 ? secure.median_us / plain.median_us : 0,
              plain.p99_us > 0 ? secure.p99_us / plain.p99_us : 0);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  md::DdsConfig cfg;
  cfg.domain_id = 231;
  cfg.ns = "/bench";
  // The transport under test: MRI_DDS_PROFILE names a participant profile, as for the services
  // (inherited by the echoing child).
  if (const char* profile = std::getenv("MRI_DDS_PROFILE"); profile && *profile) cfg.participant_profile = profile;
  int control_samples = 2000, cloud_samples = 300;
  std::string echo_layer, echo_kind, security_dir;
  for (int i = 1; i + 1 < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--echo" && i + 2 < argc) {
      echo_layer = argv[++i];
      echo_kind = argv[++i];
    } else if (a == "--domain") cfg.domain_id = std::stoi(argv[++i]);
    else if (a == "--control-samples") control_samples = std::stoi(argv[++i]);
    else if (a == "--cloud-samples") cloud_samples = std::stoi(argv[++i]);
    else if (a == "--security") security_dir = argv[++i];  // a make-pki.sh folder with a "bench" identity
  }
  if (!echo_kind.empty()) {
    if (!security_dir.empty()) {
      cfg.security_dir = security_dir;
      cfg.security_identity = "bench";
    }
    const Variant variant = variant_from(echo_layer);
    if (echo_kind == "control") return echo_main<mri_msgs::msg::Setpoint>(variant, cfg, md::QosProfile::control);
    return echo_main<mri_msgs::msg::SensorCloud>(variant, cfg, md::QosProfile::perception);
  }
  char self[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
  self[n > 0 ? n : 0] = '\0';
  std::printf("one-way latency between two processes (ping-pong / 2), domain %d, participant profile %s\n\n",
              cfg.domain_id, cfg.participant_profile.c_str());
  compare<mri_msgs::msg::Setpoint>("control (Setpoint)", "control", md::QosProfile::control, control_samples, cfg, self);
  compare<mri_msgs::msg::SensorCloud>("perception (1 MiB cloud)", "cloud", md::QosProfile::perception, cloud_samples,
                                      cfg, self);
  compare_large<mri_msgs::msg::SensorCloud>("perception (1 MiB cloud)", "cloud", md::QosProfile::perception, cloud_samples,
                                            cfg, self);
  if (!security_dir.empty()) {
    compare_security<mri_msgs::msg::Setpoint>("control, DDS Security", "control", md::QosProfile::control,
                                              control_samples, cfg, security_dir, self);
    compare_security<mri_msgs::msg::SensorCloud>("perception, DDS Security", "cloud", md::QosProfile::perception,
                                                 cloud_samples, cfg, security_dir, self);
  }
  return 0;
}
