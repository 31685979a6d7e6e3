// The mapping service: clouds from the drone and the headset in, one fused map out (local voxels,
// all voxels with provenance, the octree, the mesh), saved periodically and on stop.
#include <cstdio>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>

#include "cloud.hpp"
#include "cloud_queue.hpp"
#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "log/log.hpp"
#include "local_pacer.hpp"
#include "map_store.hpp"
#include "mapping_config.hpp"
#include "mapping_wire.hpp"
#include "service/runner.hpp"

namespace mri::mapping {
namespace {

namespace topics = dds::topics;

struct PendingCloud {
  SourceBit source;
  Eigen::Isometry3d pose;
  std::vector<Eigen::Vector3f> points;  // sensor frame
  Nanoseconds stamp_ns;
};

class MappingService final : public service::Service {
 public:
  MappingService(const MappingConfig& config, service::Context& ctx)
      : config_(config),
        ctx_(ctx),
        store_(config.map, config.mesh, config.mesh_enabled),
        local_writer_(ctx.participant, topics::map_local),
        voxels_writer_(ctx.participant, topics::map_voxels),
        octomap_writer_(ctx.participant, topics::map_octomap),
        mesh_writer_(ctx.participant, topics::map_mesh),
        mesh_marker_writer_(ctx.participant, topics::map_mesh_marker) {
    if (!config_.map_path.empty() && config_.load_on_start) {
      const std::string why = store_.load(config_.map_path);
      if (why.empty()) {
        log::info("loaded ", store_.map.occupied_count(), " occupied voxels from ", config_.map_path);
      } else if (why == "no such file") {
        log::info("no saved map at ", config_.map_path, "; starting empty");
      } else {
        // Refused: kept aside under another name, so that the next save does not overwrite it.
        const std::string aside = config_.map_path + ".refused";
        const bool moved = std::rename(config_.map_path.c_str(), aside.c_str()) == 0;
        ctx_.counters.increment("map_file.refused");
        log::warn("map file ", config_.map_path, " refused: ", why, "; starting empty",
                  moved ? "; the file is kept as " + aside : std::string("; it could not be moved aside"));
      }
    }
    worker_ = std::thread([this] { work(); });
    publisher_ = std::thread([this] { publish_loop(); });
    robot_reader_ = std::make_unique<dds::Reader<mri_msgs::msg::SensorCloud>>(
        ctx.participant, topics::robot_points, [this](const auto& m, const auto&) { on_cloud(m, kRobot); });
    device_reader_ = std::make_unique<dds::Reader<mri_msgs::msg::SensorCloud>>(
        ctx.participant, topics::headset_points, [this](const auto& m, const auto&) { on_cloud(m, kDevice); });
    odometry_reader_ = std::make_unique<dds::Reader<nav_msgs::msg::Odometry>>(
        ctx.participant, topics::robot_odometry, [this](const nav_msgs::msg::Odometry& m, const auto&) {
          const auto p = wire::odometry_position(m);
          if (!p.value) return ctx_.counters.increment(p.rejected);
          std::lock_guard<std::mutex> lock(drone_mutex_);
          drone_ = *p.value;
          if (!have_drone_) takeoff_pending_ = true;
          have_drone_ = true;
        });
    command_reader_ = std::make_unique<dds::Reader<mri_msgs::msg::MapCommand>>(
        ctx.participant, topics::map_command, [this](const mri_msgs::msg::MapCommand& m, const auto&) { on_command(m); });
  }

  ~MappingService() override {
    robot_reader_.reset();
    device_reader_.reset();
    command_reader_.reset();
    stop_.store(true);
    queue_cv_.notify_all();
    worker_.join();
    publisher_.join();
    save("stop");
  }

  service::Health health() const override { return service::Health::running(); }
  bool alive() const override {
    return SteadyClock().now_ns() - heartbeat_ns_.load() < static_cast<Nanoseconds>(5e9);
  }

 private:
  void on_cloud(const mri_msgs::msg::SensorCloud& m, SourceBit topic_source) {
    wire::Decoded<wire::CloudInput> d = wire::cloud(m, topic_source, config_.pose_tolerance);
    if (!d.value) {
      ctx_.counters.increment(d.rejected);
      return log::debug("cloud refused (", d.rejected, "): ", d.detail);
    }
    wire::CloudInput& in = *d.value;
    if (in.nonfinite) ctx_.counters.increment("points.nonfinite_dropped", in.nonfinite);
    PendingCloud pc;
    pc.source = in.source;
    pc.pose = in.sensor_to_world;
    pc.points = std::move(in.points);
    pc.stamp_ns = in.stamp_ns;
    std::lock_guard<std::mutex> lock(queue_mutex_);
    // Newest wins: at most two clouds per source wait; older ones are dropped and counted.
    if (queue_.push(std::move(pc))) ctx_.counters.increment("clouds.dropped_behind");
    queue_cv_.notify_one();
  }

  void on_command(const mri_msgs::msg::MapCommand& m) {
    const auto c = wire::command(m);
    if (!c.value) return ctx_.counters.increment(c.rejected);
    if (*c.value == wire::Command::clear) {
      std::lock_guard<std::mutex> lock(map_mutex_);
      store_.clear();
      {
        std::lock_guard<std::mutex> drone_lock(drone_mutex_);
        if (have_drone_) takeoff_pending_ = true;  // the vehicle's own volume again, where it is now
      }
      log::info("map cleared (command ", m.command_id(), ")");
      ctx_.counters.increment("commands.clear");
    } else {
      save("command");
      ctx_.counters.increment("commands.save");
    }
  }

  void work() {
    while (true) {
      PendingCloud pc;
      {
        std::unique_lock<std::mutex> lock(queue_mutex_);
        queue_cv_.wait_for(lock, std::chrono::milliseconds(200), [&] { return stop_.load() || !queue_.empty(); });
        heartbeat_ns_.store(SteadyClock().now_ns());
        if (stop_.load()) return;
        if (queue_.empty()) continue;
        pc = std::move(*queue_.pop());  // the sources in turn (cloud_queue.hpp)
      }
      const PreprocessParams& pp = pc.source == kRobot ? config_.robot_cloud : config_.device_cloud;
      const Prepared prepared = preprocess(pc.points, pc.pose, pp);
      std::lock_guard<std::mutex> lock(map_mutex_);
      const InsertStats st = store_.insert(prepared, pc.pose.translation(), pc.source);
      newest_stamp_ns_ = std::max(newest_stamp_ns_, pc.stamp_ns);
      clouds_inserted_.fetch_add(1);
      ctx_.counters.increment(pc.source == kRobot ? "clouds.robot" : "clouds.device");
      ctx_.counters.increment("points.inserted", st.hits);
    }
  }

  void publish_loop() {
    LocalPacer local_pacer(LocalPacerParams{config_.local_rate_hz, config_.local_move_m, config_.local_keepalive_s});
    const Nanoseconds slow_period = static_cast<Nanoseconds>(1e9 / config_.voxels_rate_hz);
    const Nanoseconds save_period = static_cast<Nanoseconds>(config_.save_period_s * 1e9);
    SteadyClock steady;
    Nanoseconds next_slow = steady.now_ns(), next_save = next_slow + save_period;
    std::uint64_t published_revision = ~0ull;
    while (!stop_.load()) {
      const Nanoseconds now = steady.now_ns();
      heartbeat_ns_.store(now);
      {
        Eigen::Vector3d drone;
        bool have = false, forced = false;
        {
          std::lock_guard<std::mutex> lock(drone_mutex_);
          drone = drone_;
          have = have_drone_;
          forced = takeoff_pending_;
        }
        const std::uint64_t clouds = clouds_inserted_.load();
        if (have && local_pacer.due(now * 1e-9, clouds, drone, forced)) {
          publish_local();
          local_pacer.published(now * 1e-9, clouds, drone);
        }
      }
      if (now >= next_slow) {
        publish_slow(published_revision);
        next_slow = now + slow_period;
      }
      if (!config_.map_path.empty() && now >= next_save) {
        save("period");
        next_save = now + save_period;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }

  void publish_local() {
    Eigen::Vector3d center;
    bool takeoff = false;
    {
      std::lock_guard<std::mutex> lock(drone_mutex_);
      if (!have_drone_) return;
      center = drone_;
      takeoff = takeoff_pending_;
      takeoff_pending_ = false;
    }
    mri_msgs::msg::LocalMap m;
    {
      std::lock_guard<std::mutex> lock(map_mutex_);
      if (takeoff && config_.takeoff_clear_radius_m > 0) {
        const std::size_t set = store_.map.assume_free(center, config_.takeoff_clear_radius_m, config_.takeoff_ground_z_m);
        log::info("take-off volume: ", set, " unobserved voxels within ", config_.takeoff_clear_radius_m, " m of (", center.x(),
                  ", ", center.y(), ", ", center.z(), ") taken as free");
      }
      bool truncated = false;
      std::vector<float> unknown = store_.map.unknown_border(center, config_.local_radius_m, config_.max_unknown_cells, &truncated);
      if (truncated) ctx_.counters.increment("local.unknown_truncated");
      m = wire::local_map(store_.map.local(center, config_.local_radius_m), std::move(unknown), store_.map.params().unknown_cell_m,
                          center, config_.local_radius_m, config_.map.resolution_m, store_.map.revision(), newest_stamp_ns_);
    }
    local_writer_.write(m);
  }

  void publish_slow(std::uint64_t& published_revision) {
    sensor_msgs::msg::PointCloud2 voxels;
    octomap_msgs::msg::Octomap octomap;
    mri_msgs::msg::Mesh mesh;
    visualization_msgs::msg::Marker marker;
    bool with_mesh = false;
    {
      std::lock_guard<std::mutex> lock(map_mutex_);
      if (store_.map.revision() == published_revision) return;
      published_revision = store_.map.revision();
      voxels = wire::voxels(store_.map.occupied(), newest_stamp_ns_);
      octomap = wire::octomap(store_.map.binary_octree(), config_.map.resolution_m, newest_stamp_ns_);
      if (config_.mesh_enabled) {
        store_.tsdf.update_mesh();
        Eigen::Vector3d center = Eigen::Vector3d::Zero();
        {
          std::lock_guard<std::mutex> drone(drone_mutex_);
          center = drone_;
        }
        marker = wire::mesh_marker(store_.tsdf.mesh(), newest_stamp_ns_, center, config_.local_radius_m, config_.mesh_marker_max_triangles);
        mesh = wire::mesh(store_.tsdf.mesh(), published_revision, newest_stamp_ns_);
        with_mesh = true;
      }
    }
    voxels_writer_.write(voxels);
    octomap_writer_.write(octomap);
    if (with_mesh) {
      mesh_writer_.write(mesh);
      mesh_marker_writer_.write(marker);
    }
  }

  void save(const char* why) {
    if (config_.map_path.empty()) return;
    std::lock_guard<std::mutex> lock(map_mutex_);
    if (store_.save(config_.map_path)) {
      ctx_.counters.increment("saves");
      log::debug("map saved (", why, ") to ", config_.map_path);
    } else {
      ctx_.counters.increment("save_errors");
      log::error("cannot save the map to ", config_.map_path);
    }
  }

  MappingConfig config_;
  service::Context& ctx_;
  std::mutex map_mutex_;
  MapStore store_;
  Nanoseconds newest_stamp_ns_ = 0;
  dds::Writer<mri_msgs::msg::LocalMap> local_writer_;
  dds::Writer<sensor_msgs::msg::PointCloud2> voxels_writer_;
  dds::Writer<octomap_msgs::msg::Octomap> octomap_writer_;
  dds::Writer<mri_msgs::msg::Mesh> mesh_writer_;
  dds::Writer<visualization_msgs::msg::Marker> mesh_marker_writer_;  // the same mesh for RViz2 and Foxglove
  std::mutex queue_mutex_;
  std::condition_variable queue_cv_;
  CloudQueue<PendingCloud> queue_{2};
  std::mutex drone_mutex_;
  Eigen::Vector3d drone_ = Eigen::Vector3d::Zero();
  bool have_drone_ = false;
  bool takeoff_pending_ = false;  // the take-off volume is still to be marked free
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> clouds_inserted_{0};
  std::atomic<Nanoseconds> heartbeat_ns_{SteadyClock().now_ns()};
  std::thread worker_, publisher_;
  std::unique_ptr<dds::Reader<mri_msgs::msg::SensorCloud>> robot_reader_, device_reader_;
  std::unique_ptr<dds::Reader<nav_msgs::msg::Odometry>> odometry_reader_;
  std::unique_ptr<dds::Reader<mri_msgs::msg::MapCommand>> command_reader_;
};

}  // namespace
}  // namespace mri::mapping

int main(int argc, char** argv) {
  return mri::service::run<mri::mapping::MappingConfig, mri::mapping::MappingService>(argc, argv, "mapping");
}
