# The default scenario shows the paper's three behaviours in one run, in the two-room world with a
# 0.68 m gap in the dividing wall south of the door:
#  1. FPVI with the force field: the person drags the marker through a crate; the drone stays out.
#  2. The shared map: the person places a goal behind a table in their own room, which only the
#     headset has mapped; the planner routes through the door on the merged map.
#  3. APVI with a bypass: the person pulls the drone off that path through the narrow gap; the planner
#     pauses, resumes on the far side, and the goal is reached.
name: default
description: >
  FPVI against the force field at a crate, then a goal in the person's room planned on the merged map,
  reached with a hand-guided bypass through a 0.68 m gap while the planner waits and resumes.
time_limit_s: 200

world:
  walls:
    - {from_m: [-2.0, -3.0], to_m: [8.0, -3.0], name: south}
    - {from_m: [8.0, -3.0], to_m: [8.0, 3.0], name: east}
    - {from_m: [8.0, 3.0], to_m: [-2.0, 3.0], name: north}
    - {from_m: [-2.0, 3.0], to_m: [-2.0, -3.0], name: west}
    - {from_m: [3.0, -3.0], to_m: [3.0, 3.0], thickness_m: 0.15, name: between,
       doors: [{centre_m: 2.1, width_m: 1.1}, {centre_m: 0.9, width_m: 0.68}]}
  boxes:
    - {center_m: [5.0, -2.2, 0.5], size_m: [1.0, 1.2, 1.0], name: table}
    - {center_m: [7.3, 1.8, 0.9], size_m: [0.8, 1.6, 1.8], name: cabinet}
    - {center_m: [2.0, 1.1, 0.6], size_m: [0.6, 0.8, 1.2], name: crate}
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
    - {wait_s: 5, label: both maps build up}
    - {grab: true}
    - {drag_to_m: [0.3, 1.1, 0.8], duration_s: 4, label: "FPVI, facing the crate"}
    - {wait_s: 2}
    - {drag_to_m: [2.8, 1.1, 0.8], duration_s: 4, label: the marker goes through the crate}
    - {wait_s: 4, label: pulling into the crate against the force field}
    - {drag_to_m: [0.8, 0.0, 0.8], duration_s: 5, label: back out}
    - {wait_s: 2}
    - {wait_s: 2}
    - {release: true}
    - {goal_m: [6.5, -2.0, 0.8], label: behind the table in the person's room}
    - {mode: apvi, damping: linear}
    - {wait_s: 3, label: the planner proposes a path through the door}
    - {grab: true}
    - {drag_to_m: [2.4, -2.1, 0.8], duration_s: 5, label: toward the narrow gap}
    - {drag_to_m: [3.6, -2.1, 0.8], duration_s: 8, label: through the 0.68 m gap}
    - {drag_to_m: [4.2, -1.0, 0.8], duration_s: 4, label: pull clear of the wall against the path's pull}
    - {wait_s: 3}
    - {drag_to: path, duration_s: 3, label: "back to the planned path; the planner resumes"}
    - {wait_s: 2}
    - {follow: path, speed_m_s: 0.5, timeout_s: 46, label: "along the path around the table to the goal, as it grows"}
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
  max_fpvi_rmse_m: 1.0
  min_bypass_deviation_m: 0.5
  planner_resumed: true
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
