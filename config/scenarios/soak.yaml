# A soak: the same mixed flight (FPVI drags, a goal, APVI along the path, back to the start) over and
# over, with every process's resident memory sampled by the launcher. Four runs (about 3 min) in CI;
# `mri sim soak --repeat 50` is the 30-minute version (about 35 s a run). After a minute of warm-up no process may
# grow by more than 10 %, and the reliable control stream may lose nothing.
name: soak
description: >
  The same mixed flight repeated; memory per process must stay flat after warm-up and no control
  sample may be lost.
time_limit_s: 320

world:
  walls:
    - {from_m: [-2.0, -3.0], to_m: [6.0, -3.0], name: south}
    - {from_m: [6.0, -3.0], to_m: [6.0, 3.0], name: east}
    - {from_m: [6.0, 3.0], to_m: [-2.0, 3.0], name: north}
    - {from_m: [-2.0, 3.0], to_m: [-2.0, -3.0], name: west}
  boxes:
    - {center_m: [2.5, 0.0, 1.0], size_m: [0.8, 1.2, 2.0], name: crate}
drone:
  start_m: [0.0, 0.0, 0.8]
  yaw_rad: 0.0

person:
  headset:
    position_m: [-1.2, -2.0, 1.6]
    yaw_rad: 0.6
    pitch_rad: 0.3
    look_around_rad: 0.9
    sweep_period_s: 6
  sr_to_world: {translation_m: [-1.5, -2.5, 0.0], yaw_rad: -0.4}
  spatial_mapping: {rate_hz: 3, width: 128, height: 72, horizontal_fov_rad: 1.7, max_range_m: 6.0}
  repeat: 4
  script:
    - {mode: fpvi, label: a new round}
    - {wait_s: 3}
    - {grab: true}
    - {drag_to_m: [1.0, -1.0, 0.8], duration_s: 4}
    - {drag_to_m: [1.0, 1.0, 0.8], duration_s: 4}
    - {drag_to_m: [0.0, 0.0, 0.8], duration_s: 4}
    - {release: true}
    - {goal_m: [4.5, -1.5, 0.8], label: a goal past the crate}
    - {mode: apvi, damping: linear}
    - {wait_s: 2}
    - {grab: true}
    - {drag_along: path, duration_s: 8, label: along the path}
    - {wait_for: goal_reached, timeout_s: 25}
    - {release: true}
    - {cancel_goal: true}
    - {mode: fpvi}
    - {grab: true}
    - {drag_to_m: [2.5, -1.8, 0.8], duration_s: 4, label: back to the start}
    - {drag_to_m: [0.0, 0.0, 0.8], duration_s: 5}
    - {release: true}

services:
  planning:
    region: disc
    altitude_m: 0.8
    horizon_m: 5.0
    seed: 3
  mapping:
    local_radius_m: 5.5

report:
  clearance_radius_m: 0.2
pass:
  no_collision: true
  min_clearance_m: 0.0
  no_restarts: true
  max_memory_growth: 0.10
  memory_warmup_s: 60
  no_control_loss: true
