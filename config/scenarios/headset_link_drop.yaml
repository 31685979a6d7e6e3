# The headset's link drops twice while the person pinches the marker: once in FPVI mid-drag, once in
# APVI. F_usr must be zero within the control lease and the drone hold until the link is back; then
# control resumes from where the drone is, without a jump in the command.
name: headset_link_drop
description: >
  The headset's WebSocket drops for 3 s mid-drag, in FPVI and in APVI; the drone holds and control
  resumes smoothly when the link comes back.
time_limit_s: 120

world:
  walls:
    - {from_m: [-2.0, -3.0], to_m: [6.0, -3.0], name: south}
    - {from_m: [6.0, -3.0], to_m: [6.0, 3.0], name: east}
    - {from_m: [6.0, 3.0], to_m: [-2.0, 3.0], name: north}
    - {from_m: [-2.0, 3.0], to_m: [-2.0, -3.0], name: west}
  boxes:
    - {center_m: [2.5, 1.5, 1.0], size_m: [0.8, 1.2, 2.0], name: crate}
drone:
  start_m: [0.0, 0.0, 0.8]
  yaw_rad: 0.0

person:
  headset:
    position_m: [-1.2, -2.0, 1.6]
    yaw_rad: 0.6
    pitch_rad: 0.3
    look_around_rad: 0.7
    sweep_period_s: 6
  sr_to_world: {translation_m: [-1.5, -2.5, 0.0], yaw_rad: -0.4}
  spatial_mapping: {rate_hz: 2, width: 128, height: 72, horizontal_fov_rad: 1.7, max_range_m: 6.0}
  script:
    - {wait_s: 5, label: the map builds up}
    - {grab: true}
    - {drag_by_m: [1.2, 0.0, 0.0], duration_s: 6, label: "FPVI: dragging east"}
    - {disconnect_s: 3, label: "the link drops mid-drag (the hand keeps moving)"}
    - {drag_by_m: [0.0, -1.0, 0.0], duration_s: 4, label: control again}
    - {wait_s: 2}
    - {release: true}
    - {goal_m: [4.5, -1.0, 0.8], label: a goal}
    - {mode: apvi, damping: linear}
    - {wait_s: 3, label: the planner proposes a path}
    - {grab: true}
    - {drag_along: path, duration_s: 8, label: "APVI: along the path"}
    - {disconnect_s: 3, label: "the link drops in APVI"}
    - {drag_to: path, duration_s: 3, label: back to the path}
    - {drag_along: path, duration_s: 6}
    - {release: true}
    - {wait_s: 2}

services:
  planning:
    region: disc
    altitude_m: 0.8
    horizon_m: 4.5
    seed: 5
  mapping:
    local_radius_m: 5.0

report:
  clearance_radius_m: 0.2
pass:
  no_collision: true
  min_clearance_m: 0.0
  no_restarts: true
  link_drop_holds: true
  # What a person feels as a jump is a step in the command's velocity: from the drop until 1 s after
  # the hold ends, p_c's acceleration stays within admittance.safety.max_acceleration_m_s2 (3 m/s^2).
  # (A bound on p_c's step would not do: the speed limit alone keeps a step within 15 mm.)
  link_drop_smooth: true
