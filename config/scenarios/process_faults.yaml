# Every service is killed (SIGKILL) once while the person flies the drone in FPVI: mapping, planning,
# admittance, then the headset gateway. The launcher restarts each; mapping comes back with the map it
# saved (every 2 s in a run with faults); while admittance is down the simulated drone hovers as an
# offboard fail-safe does; when the gateway goes, the person's headset reconnects; nothing is hit.
name: process_faults
description: >
  SIGKILL to mapping, planning, admittance and the headset gateway in turn during an FPVI flight;
  each comes back within 2 s and the drone touches nothing.
time_limit_s: 120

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

faults:
  - {at_s: 12, kill: mapping}
  - {at_s: 20, kill: planning}
  - {at_s: 27, kill: admittance}    # during a wait, held at the border of unobserved space, where the
                                    # drone can still swing by about 0.1 m (README, Known limits)
  - {at_s: 36, kill: headset_gateway}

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
    - {wait_s: 6, label: the map builds up}
    - {grab: true}
    - {drag_by_m: [0.8, 0.0, 0.0], duration_s: 4, label: toward the crate}
    - {wait_s: 3, label: "mapping is killed (12 s) and comes back with its map"}
    - {drag_to_m: [0.8, -1.2, 0.8], duration_s: 5}
    - {wait_s: 3, label: "planning is killed (20 s)"}
    - {drag_to_m: [1.2, -1.2, 0.8], duration_s: 3}
    - {wait_s: 6, label: "admittance is killed (27 s): the drone hovers"}
    - {drag_to_m: [0.5, 0.0, 0.8], duration_s: 4}
    - {wait_s: 6, label: "the gateway is killed (36 s): the headset reconnects"}
    - {drag_to_m: [0.0, 1.0, 0.8], duration_s: 4, label: control again}
    - {release: true}
    - {wait_s: 3}


report:
  clearance_radius_m: 0.2
pass:
  no_collision: true
  min_clearance_m: 0.0
  no_restarts: false
  max_recovery_s: 2.0
  max_hover_drift_m: 0.15
  min_map_recovered: 0.95
  max_work_resumed_s: 3.0
