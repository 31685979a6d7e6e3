# APVI with a hand-guided bypass (the paper's Sec. V-A, Fig. 3 and 4). The drone starts in FPVI and is
# dragged a little; the person places a goal behind a wall and switches to APVI. The planner routes
# through the wide door on the straight line to the goal; the person pulls the drone off that path
# through a 0.68 m gap 1.5 m to the side, and the planner resumes once the drone is back near its
# path on the far side. The planner and the admittance keep the shipped clearances.
name: apvi_narrow_gap
description: >
  FPVI drag, goal placed behind a wall, RRT* path through the wide door, hand-guided bypass through a
  0.68 m gap, the planner resumes and the goal is reached.
time_limit_s: 150

world:
  walls:
    - {from_m: [-1.5, -3.0], to_m: [6.0, -3.0], name: south}
    - {from_m: [6.0, -3.0], to_m: [6.0, 3.5], name: east}
    - {from_m: [6.0, 3.5], to_m: [-1.5, 3.5], name: north}
    - {from_m: [-1.5, 3.5], to_m: [-1.5, -3.0], name: west}
    # The dividing wall: a 1.4 m door on the straight line to the goal, a 0.68 m gap to the south.
    - {from_m: [1.8, -3.0], to_m: [1.8, 3.5], thickness_m: 0.2, name: divider,
       doors: [{centre_m: 1.5, width_m: 0.68}, {centre_m: 3.6, width_m: 1.4}]}
drone:
  start_m: [0.0, 0.0, 0.8]
  yaw_rad: 0.0

person:
  headset:
    position_m: [-0.8, -2.2, 1.6]
    yaw_rad: 0.7
    pitch_rad: 0.25
    look_around_rad: 0.9
    sweep_period_s: 6
  sr_to_world: {translation_m: [-1.0, -2.5, 0.0], yaw_rad: 0.3}
  spatial_mapping: {rate_hz: 3, width: 128, height: 72, horizontal_fov_rad: 1.7, max_range_m: 6.0}
  script:
    - {wait_s: 4, label: the map builds up}
    - {grab: true}
    - {drag_by_m: [0.6, 0.0, 0.0], duration_s: 4, label: FPVI}
    - {wait_s: 2}
    - {release: true}
    - {goal_m: [3.6, 1.2, 0.8], label: behind the wall}
    - {mode: apvi, damping: linear}
    - {wait_s: 3, label: the planner proposes a path}
    - {grab: true}
    - {drag_to_m: [1.3, -1.5, 0.8], duration_s: 5, label: toward the gap}
    - {drag_to_m: [2.4, -1.5, 0.8], duration_s: 8, label: through the 0.68 m gap}
    - {drag_to_m: [4.2, -1.2, 0.8], duration_s: 4, label: pull clear of the wall against the path's pull}
    - {wait_s: 3}
    - {drag_to: path, duration_s: 3, label: "back to the planned path; the planner resumes"}
    - {wait_s: 2}
    - {drag_to_m: [3.6, 1.2, 0.8], duration_s: 4, label: to the goal}
    - {wait_for: goal_reached, timeout_s: 40}
    - {release: true}
    - {wait_s: 2}

services:
  admittance:
    fixed_altitude: {enabled: true, altitude_m: 0.8}   # as the paper's flights
  planning:
    region: disc
    altitude_m: 0.8
    horizon_m: 4.5
    seed: 7
  mapping:
    local_radius_m: 5.0

report:
  clearance_radius_m: 0.2
pass:
  no_collision: true
  goal_reached: true
  max_fpvi_rmse_m: 0.1
  min_bypass_deviation_m: 0.5
  planner_resumed: true
  min_clearance_m: 0.0
  no_restarts: true
