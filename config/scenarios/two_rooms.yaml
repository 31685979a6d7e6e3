# Two rooms, two maps (the paper's shared spatial map). The drone maps its own room; the headset maps
# the person's room next door, which the drone has never seen. The person places a goal behind a
# table in their room; the planner, working on the merged map, routes through the door and around
# the table the drone only knows from the headset.
name: two_rooms
description: >
  The drone maps one room, the headset the adjacent one; on the merged map the drone plans through
  the door and around an obstacle only the headset has seen, and reaches the goal.
time_limit_s: 180

world:
  walls:
    - {from_m: [-2.0, -3.0], to_m: [8.0, -3.0], name: south}
    - {from_m: [8.0, -3.0], to_m: [8.0, 3.0], name: east}
    - {from_m: [8.0, 3.0], to_m: [-2.0, 3.0], name: north}
    - {from_m: [-2.0, 3.0], to_m: [-2.0, -3.0], name: west}
    - {from_m: [3.0, -3.0], to_m: [3.0, 3.0], thickness_m: 0.15, name: between,
       doors: [{centre_m: 1.5, width_m: 1.1}]}
  boxes:
    - {center_m: [5.0, -1.9, 0.5], size_m: [1.0, 1.6, 1.0], name: table}   # up to 0.25 m from the south wall: the way round is north
    - {center_m: [7.3, 1.8, 0.9], size_m: [0.8, 1.6, 1.8], name: cabinet}
    - {center_m: [0.5, 2.0, 0.6], size_m: [1.0, 0.8, 1.2], name: crate}
drone:
  start_m: [0.0, 0.0, 0.8]
  yaw_rad: 0.0

person:
  headset:
    position_m: [6.8, 0.5, 1.6]
    yaw_rad: 3.6
    pitch_rad: 0.35
    look_around_rad: 1.3
    sweep_period_s: 8
  sr_to_world: {translation_m: [7.0, 0.0, 0.0], yaw_rad: 3.14159}
  spatial_mapping: {rate_hz: 3, width: 128, height: 72, horizontal_fov_rad: 1.7, max_range_m: 6.0}
  script:
    - {wait_s: 8, label: both maps build up}
    - {goal_m: [6.4, -1.4, 0.8], label: behind the table in the person's room}
    - {mode: apvi, damping: linear}
    - {wait_s: 3, label: the planner proposes a path}
    - {grab: true}
    - {follow: path, speed_m_s: 0.35, timeout_s: 90, label: "guiding along the path, through the door and round the table, as it grows"}
    - {release: true}
    - {wait_s: 2}

services:
  admittance:
    fixed_altitude: {enabled: true, altitude_m: 0.8}   # as the paper's flights
  planning:
    region: disc
    altitude_m: 0.8
    horizon_m: 5.0
    seed: 3
  mapping:
    local_radius_m: 5.5

report:
  clearance_radius_m: 0.2
  regions:
    # The rooms' inner surfaces (wall faces included) from 5 cm above the floor to the wall tops.
    - {name: person_room, min_m: [3.05, -2.97, 0.05], max_m: [7.97, 2.97, 2.5]}
    - {name: drone_room, min_m: [-1.97, -2.97, 0.05], max_m: [2.95, 2.97, 2.5]}
pass:
  no_collision: true
  goal_reached: true
  min_clearance_m: 0.0
  # The headset alone covers 60-65 % of the person's room, so a recall floor alone does not prove
  # fusion: the merged map must also add to the better source. The gain is what the drone sees of
  # the room that the headset does not, which depends on the drone's own flight: 4.4-14.2 points over
  # six runs here (drone alone 35-60 %). A map that dropped either source gains 0, so 2 points tell a
  # working fusion from a broken one. And the planner, on the merged map, must go
  # around the table that only the headset saw (the straight line to the goal crosses it). 0.2 m is
  # the drone's radius: its body never touches the table.
  min_recall: [{map: merged, region: person_room, at_least: 0.6}]
  min_fusion_gain: [{region: person_room, at_least: 0.02}]
  paths_around: [{name: table, at_least_m: 0.2}]
  no_restarts: true
