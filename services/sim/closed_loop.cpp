#include "closed_loop.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <memory>
#include <random>

#include "admittance_config.hpp"
#include "config/config.hpp"
#include "force_source.hpp"
#include "gateway_config.hpp"
#include "mapping_config.hpp"
#include "quadrotor.hpp"

namespace mri::sim {

namespace {

// Casts one ray per pixel of a pinhole sensor at pose (x forward, y left, z up) into the world.
void scan(const World& world, const Eigen::Vector3d& origin, const Eigen::Matrix3d& R, const RaySensor& s,
          std::vector<Eigen::Vector3f>& hits, std::vector<Eigen::Vector3f>& far) {
  hits.clear();
  far.clear();
  const double f = (s.width / 2.0) / std::tan(s.horizontal_fov_rad / 2);
  for (int v = 0; v < s.height; ++v)
    for (int u = 0; u < s.width; ++u) {
      const Eigen::Vector3d d_cam(f, (s.width / 2.0 - (u + 0.5)), (s.height / 2.0 - (v + 0.5)));
      const Eigen::Vector3d d = (R * d_cam).normalized();
      const auto t = world.raycast(origin, d, s.max_range_m);
      const Eigen::Vector3d end = origin + d * (t ? *t : s.max_range_m);
      (t ? hits : far).push_back(end.cast<float>());
    }
}

Eigen::Matrix3d yaw_pitch(double yaw, double pitch) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY())).toRotationMatrix();
}

constexpr std::int64_t kNs = 1000000000;

}  // namespace

LoopParams shipped_loop_params(const std::string& dir) {
  LoopParams p;
  admittance::AdmittanceConfig a;
  a.load(config::Node::load_file(dir + "/admittance.yaml").child("admittance"));
  p.controller = a.controller;
  p.control_rate_hz = a.rate_hz;
  p.robot_radius_m = a.robot_radius_m;
  mapping::MappingConfig m;
  m.load(config::Node::load_file(dir + "/mapping.yaml").child("mapping"));
  p.map = m.map;
  p.local_radius_m = m.local_radius_m;
  p.local_rate_hz = m.local_rate_hz;
  p.max_unknown_cells = m.max_unknown_cells;
  p.takeoff_clear_radius_m = m.takeoff_clear_radius_m;
  p.takeoff_ground_z_m = m.takeoff_ground_z_m;
  p.camera.max_range_m = m.robot_cloud.max_range_m;
  p.headset.max_range_m = m.device_cloud.max_range_m;
  gateway::GatewayConfig g;
  g.load(config::Node::load_file(dir + "/headset_gateway.yaml").child("headset_gateway"));
  p.marker = g.marker_filter;
  p.user_force = g.user_force;
  p.force_rate_hz = g.force_rate_hz;
  p.force_max_rate_hz = g.force_max_rate_hz;
  return p;
}

EpisodeResult run_episode(const Episode& ep, const LoopParams& P, std::vector<TraceRow>* trace) {
  timespec cpu0{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &cpu0);
  EpisodeResult r;
  r.seed = ep.seed;
  r.apvi = ep.apvi;

  QuadrotorState init;
  init.position = ep.start;
  init.attitude = Eigen::Quaterniond(Eigen::AngleAxisd(ep.start_yaw_rad, Eigen::Vector3d::UnitZ()));
  Quadrotor quad(QuadrotorParams{}, init);
  admittance::Controller ctl(P.controller);
  mapping::FusedMap map(P.map);
  gateway::MarkerFilter filter(P.marker);
  gateway::ForcePacer pacer(P.force_rate_hz, P.force_max_rate_hz);
  bool was_pinched = false;
  map.assume_free(ep.start, P.takeoff_clear_radius_m, P.takeoff_ground_z_m);
  if (ep.apvi && ep.path.size() >= 2) {
    ctl.on_mode(admittance::Mode::apvi, P.controller.damping_function);
    ctl.on_path(ep.path, 1);
  }

  // Every rate as a whole number of physics steps.
  const double dt = 1.0 / P.physics_rate_hz;
  auto every = [&](double hz) { return std::max(1L, std::lround(P.physics_rate_hz / hz)); };
  const long control_every = every(P.control_rate_hz), marker_every = every(P.marker_rate_hz), camera_every = every(P.camera.rate_hz),
             headset_every = every(P.headset.rate_hz), local_every = every(P.local_rate_hz);
  const double control_dt = control_every * dt;

  // The person's script as times.
  double total = ep.warmup_s;
  for (const Drag& d : ep.drags) total += 0.5 + d.hold_s + 5.0;  // an upper bound; the script ends it
  Eigen::Vector3d marker = ep.start, from = ep.start;
  bool pinched = false;
  std::size_t drag = 0;
  double phase_start = ep.warmup_s;
  enum class Phase { warmup, moving, holding, done } phase = Phase::warmup;
  double end_time = total + 2.0;

  TrackingSetpoint sp;
  sp.position = ep.start;
  sp.yaw_rad = ep.start_yaw_rad;
  TrackingGains gains;
  std::vector<Eigen::Vector3f> hits, far;
  bool in_collision = false;
  Eigen::Vector3d last_p = ep.start;

  for (long k = 0;; ++k) {
    const double t = k * dt;
    const std::int64_t now = static_cast<std::int64_t>(std::llround(t * 1e9)) + kNs;
    if (t > end_time) break;
    const QuadrotorState& s = quad.state();

    // The person.
    if (phase == Phase::warmup && t >= ep.warmup_s) {
      if (ep.drags.empty()) {
        phase = Phase::done;
        end_time = t + 2.0;
      } else {
        phase = Phase::moving;
        from = marker = s.position;
        pinched = true;
        phase_start = t;
      }
    }
    if (phase == Phase::moving || phase == Phase::holding) {
      const Drag& d = ep.drags[drag];
      const double length = (d.target - from).norm();
      const double move_s = std::max(0.05, length / std::max(0.05, d.speed_m_s));
      if (phase == Phase::moving) {
        const double u = std::min(1.0, (t - phase_start) / move_s);
        marker = from + u * (d.target - from);
        if (u >= 1.0) {
          phase = Phase::holding;
          phase_start = t;
        }
      } else if (t - phase_start >= d.hold_s) {
        if (d.release_after) pinched = false;
        ++drag;
        if (drag >= ep.drags.size()) {
          phase = Phase::done;
          end_time = t + 2.0;
        } else {
          phase = Phase::moving;
          // A released marker is grabbed again where the hologram is: on the drone.
          from = pinched ? marker : s.position;
          marker = from;
          pinched = true;
          phase_start = t;
        }
      }
    }
    // F_usr as the gateway sends it: at each marker and pinch (at most force_max_rate_hz), and at
    // force_rate_hz between them.
    if (k % marker_every == 0) {
      filter.update(marker, t);
      pacer.event();
    }
    if (pinched != was_pinched) pacer.event();
    was_pinched = pinched;
    if (pacer.due(t)) {
      pacer.published(t);
      if (filter.initialised()) {
        const Eigen::Vector3d pu = filter.position(t), vu = filter.velocity(t);
        admittance::ForceInput f;
        f.force_n = pinched ? gateway::user_force(pu, vu, s.position, s.velocity, P.user_force) : Eigen::Vector3d::Zero();
        f.marker_position = pu;
        f.marker_velocity = vu;
        f.active = pinched;
        f.received_ns = now;
        ctl.on_force(f);
      }
    }

    // The sensors and the map.
    if (k % camera_every == 0) {
      scan(ep.world, s.position, s.attitude.toRotationMatrix(), P.camera, hits, far);
      map.insert(hits, far, s.position, mapping::kRobot);
    }
    if (k % headset_every == 0) {
      const double look = ep.headset_yaw_rad + ep.headset_sweep_rad * std::sin(2 * M_PI * t / 8.0);
      scan(ep.world, ep.headset_position, yaw_pitch(look, 0.35), P.headset, hits, far);
      map.insert(hits, far, ep.headset_position, mapping::kDevice);
    }
    if (k % local_every == 0) {
      const mapping::VoxelList v = map.local(s.position, P.local_radius_m);
      auto unknown = std::make_shared<std::vector<float>>(map.unknown_border(s.position, P.local_radius_m, P.max_unknown_cells));
      r.occupied_voxels = v.xyz.size() / 3;
      r.unknown_border_cells = unknown->size() / 3;
      ctl.on_local_map(std::make_shared<std::vector<float>>(v.xyz), P.map.resolution_m, std::move(unknown), map.params().unknown_cell_m);
    }

    // The controller, on the true state (odometry of a good estimator).
    if (k % control_every == 0) {
      admittance::OdometryInput o;
      o.position = s.position;
      o.velocity = s.velocity;
      o.yaw_rad = quad.yaw();
      o.received_ns = now;
      ctl.on_odometry(o);
      const admittance::ControllerOutput out = ctl.step(now, control_dt);
      if (out.publish_setpoint) {
        const double accel = (out.velocity - sp.velocity).norm() / control_dt;
        if (accel > r.max_command_acceleration_m_s2) {
          r.max_command_acceleration_m_s2 = accel;
          r.max_command_acceleration_time_s = t;
        }
        // A step within the limit can show a hair above it from rounding.
        if (accel > P.controller.safety.max_acceleration_m_s2 * (1 + 1e-6) + 1e-9) ++r.command_over_limit_steps;
        sp.position = out.position;
        sp.velocity = out.velocity;
        sp.acceleration = out.acceleration;
        sp.yaw_rad = out.yaw_rad;
      }
      if (trace)
        trace->push_back({t, s.position, s.velocity, sp.position, sp.velocity, marker,
                          ep.world.distance(s.position) - P.robot_radius_m, out.vehicle_clearance_m, out.safety_governed, pinched});
    }

    quad.step(quad.control(sp, gains), dt);

    // What the person would see: the body against the world.
    const Eigen::Vector3d p = quad.state().position;
    const double clearance = ep.world.distance(p) - P.robot_radius_m;
    if (clearance < r.min_clearance_m) {
      r.min_clearance_m = clearance;
      r.worst_position = p;
      r.worst_time_s = t;
    }
    const bool hit = clearance < 0;
    if (hit && !in_collision) ++r.collisions;
    in_collision = hit;
    r.max_speed_m_s = std::max(r.max_speed_m_s, quad.state().velocity.norm());
    r.distance_flown_m += (p - last_p).norm();
    last_p = p;
    r.flight_s = t;
  }
  timespec cpu1{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &cpu1);
  r.cpu_s = static_cast<double>(cpu1.tv_sec - cpu0.tv_sec) + 1e-9 * static_cast<double>(cpu1.tv_nsec - cpu0.tv_nsec);
  return r;
}

Episode random_episode(std::uint64_t seed, double takeoff_clear_m) {
  std::mt19937_64 rng(seed);
  auto uni = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); };
  auto chance = [&](double p) { return uni(0, 1) < p; };
  Episode ep;
  ep.seed = seed;
  World& w = ep.world;
  // The room: 6-10 m by 5-8 m, walls 2.5 m high; a ceiling in a third of the worlds.
  const double lx = uni(6, 10), ly = uni(5, 8);
  const double height = 2.5;
  if (chance(0.35)) w.set_ceiling(uni(1.8, 2.6));
  w.add_wall({0, 0}, {lx, 0}, 0.15, height, {}, "south");
  w.add_wall({lx, 0}, {lx, ly}, 0.15, height, {}, "east");
  w.add_wall({lx, ly}, {0, ly}, 0.15, height, {}, "north");
  w.add_wall({0, ly}, {0, 0}, 0.15, height, {}, "west");
  // An inner wall across the room with one or two doors.
  if (chance(0.7)) {
    const double x = uni(0.35, 0.65) * lx;
    std::vector<std::pair<double, double>> doors{{uni(1.0, ly - 1.0), uni(0.7, 1.2)}};
    if (chance(0.3)) doors.push_back({uni(0.6, ly - 0.6), uni(0.68, 1.0)});
    w.add_wall({x, 0}, {x, ly}, 0.12, height, doors, "inner");
  }
  const int boxes = static_cast<int>(uni(1, 4.99));
  for (int i = 0; i < boxes; ++i) {
    Box b;
    b.size = Eigen::Vector3d(uni(0.3, 1.2), uni(0.3, 1.2), uni(0.4, 2.0));
    b.center = Eigen::Vector3d(uni(0.8, lx - 0.8), uni(0.8, ly - 0.8), b.size.z() / 2);
    b.yaw_rad = uni(-0.8, 0.8);
    b.name = "box";
    w.add(b);
  }
  const int pillars = static_cast<int>(uni(0, 3.99));
  for (int i = 0; i < pillars; ++i) {
    Cylinder c;
    c.center = Eigen::Vector2d(uni(0.8, lx - 0.8), uni(0.8, ly - 0.8));
    c.radius_m = uni(0.05, 0.3);
    c.z_max_m = height;
    c.name = "pillar";
    w.add(c);
  }
  // The drone starts in free space. The take-off volume is taken as free (the operator's check before
  // flight), so nothing but the ground may lie in it: at least takeoff_clear_m from every obstacle
  // other than the floor, and 0.8 m from everything. (A start 0.8 m below a ceiling put the space
  // beyond the ceiling into the volume taken as free.)
  const double from_obstacles = std::max(0.8, takeoff_clear_m + 0.05);
  auto start_ok = [&](const Eigen::Vector3d& p) {
    World above_floor = w;  // everything but the ground (the take-off volume stops one voxel above it)
    above_floor.set_floor(false);
    return w.distance(p) > 0.8 && above_floor.distance(p) > from_obstacles;
  };
  bool placed = false;
  for (int tries = 0; tries < 400 && !placed; ++tries) {
    ep.start = Eigen::Vector3d(uni(0.8, lx - 0.8), uni(0.8, ly - 0.8), uni(0.6, 1.3));
    placed = start_ok(ep.start);
  }
  // A crowded room: the best point of a grid, and if even that does not fit, pillars, then boxes, go
  // one by one, then the ceiling (the walls stay).
  auto best_on_grid = [&] {
    World above_floor = w;
    above_floor.set_floor(false);
    double best = -1;
    for (double x = 0.8; x <= lx - 0.8; x += 0.1)
      for (double y = 0.8; y <= ly - 0.8; y += 0.1)
        for (double z = 0.6; z <= 1.3; z += 0.05) {
          const Eigen::Vector3d q(x, y, z);
          const double d = std::min(above_floor.distance(q), w.distance(q) + 0.25);
          if (d > best) {
            best = d;
            ep.start = q;
          }
        }
    return start_ok(ep.start);
  };
  if (!placed) placed = best_on_grid();
  while (!placed && (w.remove_last("pillar") || w.remove_last("box"))) placed = best_on_grid();
  if (!placed) {
    w.set_ceiling(std::nullopt);
    placed = best_on_grid();
  }
  ep.start_yaw_rad = uni(-M_PI, M_PI);
  // The person stands somewhere free and looks roughly at the drone.
  for (int tries = 0; tries < 200; ++tries) {
    ep.headset_position = Eigen::Vector3d(uni(0.5, lx - 0.5), uni(0.5, ly - 0.5), 1.6);
    if (w.distance(ep.headset_position) > 0.4) break;
  }
  const Eigen::Vector3d look = ep.start - ep.headset_position;
  ep.headset_yaw_rad = std::atan2(look.y(), look.x());
  ep.headset_sweep_rad = uni(0.3, 1.5);
  ep.warmup_s = uni(1.0, 3.0);
  // Drags: along a random direction (a third of them steeply down into the floor or up into the
  // ceiling), to up to 2 m behind the first surface that way, at 0.3-4 m/s.
  const int drags = static_cast<int>(uni(3, 6.99));
  const Eigen::Vector3d from = ep.start;
  for (int i = 0; i < drags; ++i) {
    Eigen::Vector3d dir(uni(-1, 1), uni(-1, 1), uni(-0.3, 0.3));
    if (chance(0.2)) dir.z() = uni(-3, -1);
    else if (chance(0.12)) dir.z() = uni(1, 3);
    if (dir.norm() < 1e-3) dir = Eigen::Vector3d::UnitX();
    dir.normalize();
    const auto hit = w.raycast(from, dir, 8.0);
    const double reach = hit ? *hit + uni(0.0, 2.0) : uni(1.0, 4.0);
    Drag d;
    d.target = from + dir * reach;
    d.speed_m_s = uni(0.3, 4.0);
    d.hold_s = uni(0.5, 3.0);
    d.release_after = chance(0.25);
    ep.drags.push_back(d);
  }
  // APVI in a third of the episodes: a straight path from the start, which may run through anything;
  // the person drags across it.
  if (chance(0.33)) {
    ep.apvi = true;
    const double a = uni(-M_PI, M_PI);
    ep.path = {ep.start, ep.start + Eigen::Vector3d(std::cos(a), std::sin(a), 0) * uni(2.0, 5.0)};
  }
  return ep;
}

}  // namespace mri::sim
