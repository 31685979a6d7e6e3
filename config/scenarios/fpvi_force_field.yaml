# FPVI against the obstacle force field (the paper's Sec. V-B, Fig. 5). The person drags the marker
# through a crate, from the front and then from the side; F_rep (F_s = 8 N, lambda = 1, h = 1.5 m)
# and the safety envelope keep the drone out while the reference passes through the obstacle.
name: fpvi_force_field
description: >
  The person drags the marker straight through a crate, then sideways along it; the force field and
  the safety envelope keep the drone out of it while the reference goes through.
time_limit_s: 120

world:
  walls:
    - {from_m: [-2.0, -3.0], to_m: [6.0, -3.0], name: south}
    - {from_m: [6.0, -3.0], to_m: [6.0, 3.0], name: east}
    - {from_m: [6.0, 3.0], to_m: [-2.0, 3.0], name: north}
    - {from_m: [-2.0, 3.0], to_m: [-2.0, -3.0], name: west}
  boxes:
    - {center_m: [2.5, 0.0, 1.0], size_m: [0.8, 1.2, 2.0], name: crate}
  cylinders:
    - {center_m: [1.0, 2.0], radius_m: 0.25, height_m: 2.5, name: pillar}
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
    - {wait_s: 4, label: the map builds up}
    - {grab: true}
    - {drag_by_m: [0.8, 0.0, 0.0], duration_s: 4, label: free flight toward the crate}
    - {wait_s: 2}
    - {drag_to_m: [3.5, 0.0, 0.8], duration_s: 8, label: the marker goes through the crate}
    - {wait_s: 5, label: pulling into the crate}
    - {drag_to_m: [1.0, 0.0, 0.8], duration_s: 5, label: back out}
    - {drag_to_m: [1.2, -1.5, 0.8], duration_s: 4}
    - {drag_to_m: [2.5, -0.1, 0.8], duration_s: 7, label: into its south face}
    - {wait_s: 4, label: pulling into the crate}
    - {drag_to_m: [1.2, -1.5, 0.8], duration_s: 4, label: away}
    - {release: true}
    - {wait_s: 3}


report:
  clearance_radius_m: 0.2
pass:
  no_collision: true
  min_clearance_m: 0.0
  no_restarts: true
  no_control_loss: true
