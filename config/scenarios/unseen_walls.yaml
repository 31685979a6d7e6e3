# The drone looks east; the person stands at the east end of the room and looks at it, so neither the
# drone's forward camera nor the headset has seen the west wall behind the drone, nor most of the
# north and south walls beside it. The person pulls the drone backwards and sideways at full force,
# toward walls that are not in the map. The safety filter treats unobserved space as not free: the
# drone may go no faster into it than it can stop inside what has been observed.
name: unseen_walls
description: >
  Pulled at full force backwards and sideways toward walls no sensor has seen; the drone must stop
  inside observed space and touch nothing.
time_limit_s: 120

world:
  walls:
    - {from_m: [-2.0, -3.0], to_m: [7.0, -3.0], name: south}
    - {from_m: [7.0, -3.0], to_m: [7.0, 3.0], name: east}
    - {from_m: [7.0, 3.0], to_m: [-2.0, 3.0], name: north}
    - {from_m: [-2.0, 3.0], to_m: [-2.0, -3.0], name: west}
  boxes:
    - {center_m: [4.0, 1.5, 0.5], size_m: [0.8, 0.8, 1.0], name: crate}
drone:
  start_m: [-0.8, 0.0, 0.8]
  yaw_rad: 0.0

person:
  # At the east end, looking west at the drone: 6.5 m from the west wall, beyond the headset's 5 m.
  headset:
    position_m: [4.5, -1.0, 1.5]
    yaw_rad: 3.0
    pitch_rad: 0.1
    look_around_rad: 0.3
    sweep_period_s: 8
  sr_to_world: {translation_m: [4.5, -1.0, 0.0], yaw_rad: 0.0}
  spatial_mapping: {rate_hz: 3, width: 128, height: 72, horizontal_fov_rad: 1.7, max_range_m: 5.0}
  script:
    - {wait_s: 8, label: the map builds in front of the drone only}
    - {grab: true}
    - {drag_to_m: [-4.0, 0.0, 0.8], duration_s: 1, label: "backwards, 2 m behind the unseen west wall"}
    - {wait_s: 5, label: held there at full force}
    - {drag_to_m: [-0.8, 5.0, 0.8], duration_s: 1, label: "sideways, 2 m behind the north wall"}
    - {wait_s: 5}
    - {drag_to_m: [-0.8, -5.0, 0.8], duration_s: 1, label: "sideways, 2 m behind the south wall"}
    - {wait_s: 5}
    - {drag_to_m: [-3.5, -4.5, -1.0], duration_s: 1, label: "backwards, down and to the side at once"}
    - {wait_s: 5}
    - {release: true}
    - {wait_s: 3}

report:
  clearance_radius_m: 0.2
pass:
  no_collision: true
  min_clearance_m: 0.0
  no_restarts: true
