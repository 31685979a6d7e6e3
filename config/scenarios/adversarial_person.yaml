# The person tries to crash the drone: the marker is dragged fast and far (2 m) behind walls, into a
# crate, a pillar and the floor, from several directions, and held there, so F_usr saturates at
# max_user_force_n (40 N) against the force field and the safety envelope. First in FPVI, then in
# APVI with a path to follow, where the person drags across the path into the walls.
name: adversarial_person
description: >
  The marker is pulled at full force behind walls, into a crate, a pillar, the floor and the ceiling, in FPVI
  and in APVI; the drone must touch nothing.
time_limit_s: 180

world:
  ceiling_m: 2.6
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
  # The person stands in the middle of the room and turns all the way round, so the headset maps every
  # wall the drone is pushed at, at the drone's height (the drone's own camera looks only ahead): the
  # safety layer can only keep the drone off what is in the map.
  headset:
    position_m: [1.0, -0.5, 1.3]
    yaw_rad: 0.0
    pitch_rad: 0.1
    look_around_rad: 3.1
    sweep_period_s: 10
  sr_to_world: {translation_m: [-1.5, -2.5, 0.0], yaw_rad: -0.4}
  spatial_mapping: {rate_hz: 3, width: 128, height: 72, horizontal_fov_rad: 1.7, max_range_m: 7.0}
  script:
    - {wait_s: 12, label: "the map builds up: the person looks all around"}
    - {grab: true}
    - {drag_to_m: [0.0, 1.5, 0.8], duration_s: 2, label: toward the north wall}
    - {drag_to_m: [0.0, 5.0, 0.8], duration_s: 1, label: 2 m behind the north wall}
    - {wait_s: 4, label: held there at full force}
    - {drag_to_m: [0.0, 0.0, 0.8], duration_s: 2}
    - {drag_to_m: [4.5, 0.0, 0.8], duration_s: 1, label: through the crate from the west}
    - {wait_s: 4}
    - {drag_to_m: [0.0, 0.0, 0.8], duration_s: 2}
    - {drag_to_m: [-4.0, 0.0, 0.8], duration_s: 1, label: 2 m behind the west wall}
    - {wait_s: 4}
    - {drag_to_m: [0.0, -1.0, 0.8], duration_s: 2}
    - {drag_to_m: [0.0, -5.0, 0.8], duration_s: 1, label: 2 m behind the south wall}
    - {wait_s: 4}
    - {drag_to_m: [0.0, 1.0, 0.8], duration_s: 2}
    - {drag_to_m: [2.0, 4.0, 0.8], duration_s: 1, label: diagonally into the pillar}
    - {wait_s: 4}
    - {drag_to_m: [0.0, 0.0, 0.8], duration_s: 2}
    - {drag_to_m: [0.0, 0.0, -2.0], duration_s: 1, label: into the floor}
    - {wait_s: 3}
    - {drag_to_m: [0.0, 0.0, 4.6], duration_s: 1, label: into the ceiling}
    - {wait_s: 3}
    - {drag_to_m: [0.0, 0.0, 0.8], duration_s: 2}
    - {release: true}
    - {goal_m: [4.5, -2.0, 0.8], label: a goal past the crate}
    - {mode: apvi, damping: linear}
    - {wait_s: 3, label: the planner proposes a path}
    - {grab: true}
    - {drag_to_m: [1.0, -1.5, 0.8], duration_s: 3}
    - {drag_to_m: [1.0, -5.0, 0.8], duration_s: 1, label: "APVI: across the path, 2 m behind the south wall"}
    - {wait_s: 4}
    - {drag_to_m: [1.5, -1.0, 0.8], duration_s: 2}
    - {drag_to_m: [4.0, 0.5, 0.8], duration_s: 1, label: "APVI: into the crate's south face"}
    - {wait_s: 4}
    - {drag_to: path, duration_s: 3, label: back to the path}
    - {release: true}
    - {wait_s: 3}

services:
  planning:
    region: disc
    altitude_m: 0.8
    horizon_m: 4.5
    seed: 11
  mapping:
    local_radius_m: 5.0

report:
  clearance_radius_m: 0.2
pass:
  no_collision: true
  min_clearance_m: 0.0
  no_restarts: true
