// The recorder: every pipeline topic, for the length of a run, into one MCAP file in the ros2 profile
// (common/bag): each sample's bytes as they came off the wire, with the time it arrived on the
// pipeline's shared clock. It writes as it goes, in bounded memory, so that a run killed at any point
// leaves a file readable to about a second before (mri record --recover completes it). The report
// reads it back (services/sim/recording_mcap.hpp).
#include <malloc.h>

#include <algorithm>

#include "bag/bag.hpp"
#include "dds/topics.hpp"
#include "log/log.hpp"
#include "service/runner.hpp"

namespace mri::sim {
namespace {

// What a run keeps. Every topic by default, except what would make a minute of flight a gigabyte:
// the cameras' clouds (9 MB/s), the local map and the voxels at most every 2 s (about 0.5 MB/s
// between them; the newest at the end always), and the mesh and the OctoMap only as they are at the
// end (a mesh is several MB). `mri record` takes anything else live.
struct RecorderConfig {
  std::string output = "recording.mcap";
  std::string compression = "zstd";  // none, zstd or lz4
  std::vector<std::string> exclude_topics{"robot/points", "headset/points"};
  std::vector<std::string> final_only_topics{"map/mesh", "map/mesh_marker", "map/octomap"};
  double map_local_rate_hz = 0.5;   // 0: every one
  double map_voxels_rate_hz = 0.5;  // 0: every one

  void load(config::Node n) {
    n.read("output", output);
    if (output.empty()) n.fail("output", "a file to write is required");
    n.read("compression", compression);
    try {
      mcap::parse_compression(compression);
    } catch (const std::invalid_argument& e) {
      n.fail("compression", e.what());
    }
    n.read("exclude_topics", exclude_topics);
    n.read("final_only_topics", final_only_topics);
    for (const auto* list : {&exclude_topics, &final_only_topics})
      for (const auto& t : *list)
        if (!dds::pipeline_topic(t)) n.fail(list == &exclude_topics ? "exclude_topics" : "final_only_topics", "no pipeline topic '" + t + "'");
    n.read("map_local_rate_hz", map_local_rate_hz, 0.0, 1000.0);
    n.read("map_voxels_rate_hz", map_voxels_rate_hz, 0.0, 1000.0);
  }
};

class Recorder final : public service::Service {
 public:
  Recorder(const RecorderConfig& config, service::Context& ctx) : config_(config), ctx_(ctx) {
    // Samples of up to several MB pass through here one after another: with glibc's adaptive
    // threshold they would soon come from the heap and leave it fragmented; mapped, each goes back
    // to the system when freed, and the recorder's memory stays flat.
    mallopt(M_MMAP_THRESHOLD, 256 * 1024);
    std::vector<const dds::TopicRow*> topics;
    for (const dds::TopicRow& t : dds::pipeline_topics())
      if (std::find(config.exclude_topics.begin(), config.exclude_topics.end(), t.name) == config.exclude_topics.end()) topics.push_back(&t);
    bag::RecordOptions o;
    o.mcap.compression = mcap::parse_compression(config.compression);
    o.max_rate_hz[dds::topics::map_local.name] = config.map_local_rate_hz;
    o.max_rate_hz[dds::topics::map_voxels.name] = config.map_voxels_rate_hz;
    o.final_only = config.final_only_topics;
    o.metadata.push_back({"mri.recording", {{"namespace", ctx.participant.config().ns}, {"start_ns", std::to_string(ctx.clock.now_ns())}}});
    // A participant of its own: the service's writes diagnostics typed, the recorder reads it raw.
    dds::DdsConfig raw = ctx.participant.config();
    if (raw.security_identity.empty()) raw.security_identity = "recorder";  // its DDS Security identity
    participant_ = std::make_unique<dds::Participant>(raw, "recorder_bag", &ctx.counters);
    bag_ = std::make_unique<bag::Recorder>(*participant_, topics, config.output, ctx.clock, o);
    log::info("recording ", topics.size(), " topics to ", config_.output);
  }

  ~Recorder() override {
    // The control path's own reliable stream: what it lost must stay 0.
    const dds::ReaderStats control = bag_->reader_stats(dds::topics::control_setpoint.name);
    bag_->metadata("mri.recorder", {{"end_ns", std::to_string(ctx_.clock.now_ns())},
                                    {"setpoints_received", std::to_string(control.received)},
                                    {"setpoints_lost", std::to_string(control.sample_lost)}});
    bag_->close();
    const bag::RecordStats s = bag_->stats();
    log::info("wrote ", config_.output, ": ", s.messages, " messages, ", s.bytes / 1000000.0, " MB of samples, ", s.dropped, " dropped");
  }

  service::Health health() const override {
    const bag::RecordStats s = bag_->stats();
    if (s.dropped > 0) return service::Health::degraded(std::to_string(s.dropped) + " samples dropped: the disk is behind");
    return service::Health::running(std::to_string(s.messages) + " messages recorded");
  }

 private:
  RecorderConfig config_;
  service::Context& ctx_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<bag::Recorder> bag_;
};

}  // namespace
}  // namespace mri::sim

int main(int argc, char** argv) { return mri::service::run<mri::sim::RecorderConfig, mri::sim::Recorder>(argc, argv, "recorder"); }
