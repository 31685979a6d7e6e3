# The admittance service (services/admittance). Every key is optional; shown are the defaults.
dds:
  domain_id: 0
  namespace: /mri
log:
  level: info
admittance:
  rate_hz: 100                          # control loop, steady clock
  loop_priority: 50                     # > 0: SCHED_FIFO priority of the loop (needs CAP_SYS_NICE; without it: normal priority); 0: normal
  mass_kg: [2.4, 2.4, 2.4]              # M (paper)
  stiffness_kg_s2: [20, 20, 20]         # K (paper)
  fpvi_damping_kg_s: [20, 20, 20]       # D in FPVI (paper)
  apvi_damping_min_kg_s: [1, 1, 1]      # D at theta = 0 in APVI (paper)
  apvi_damping_max_kg_s: [70, 70, 70]   # D at theta = pi in APVI (paper)
  damping_function: linear              # linear | squared | exponential
  max_user_force_n: 40                  # larger user forces are scaled down to this (and counted)
  odometry_timeout_s: 0.1               # older odometry: HOLD
  force_timeout_s: 0.3                  # no user force for this long: HOLD
  segment_advance_radius_m: 0.15        # next segment once the drone is this close to P_Si
  segment_advance_max_offset_m: 0.6     # or once past P_Si, but only within this of it (planning's deviation_m)
  handover_s: 1.5                       # reference blend on mode change, new path, next segment, resume
  max_path_points: 2000
  repulsion:
    surface_force_n: 8.0                # F_s (paper)
    decay_per_m: 1.0                    # lambda (paper)
    horizon_m: 1.5                      # h (paper)
    in_apvi: true                       # the field also acts while following a path
  yaw:                                  # the heading turns toward the person's horizontal pull, so the
    follows_pull: true                  # forward camera sees where the drone goes (false: keep the heading)
    rate_rad_s: 1.0
    min_force_n: 2.0                    # weaker pulls leave the heading as it is
  fixed_altitude:
    enabled: false
    altitude_m: 0.8                     # the paper's flights
  safety:
    max_speed_m_s: 1.5
    max_acceleration_m_s2: 3.0
    tracking_gain_per_s: 8.0            # while a rule binds, the output is pulled back onto the admittance state
    # The vehicle model of the braking governor (see docs/admittance.md, Safety): after a setpoint change the
    # vehicle's velocity follows within vehicle_lag_s, and it can brake at braking_m_s2. Set them to what the
    # vehicle does: the simulated quadrotor's velocity loop takes 1/k_v = 0.25 s and its attitude keeps the old
    # acceleration for about 0.1 s more; past a setpoint that stopped, its position loop brakes at 1.5-2 m/s^2.
    vehicle_lag_s: 0.35
    braking_m_s2: 2.0
    geofence_min_m: [-20, -20, 0.0]
    geofence_max_m: [20, 20, 3.0]
    robot_radius_m: 0.2
    obstacle_margin_m: 0.05             # the vehicle stays robot_radius + margin (+ half a cell) from occupied and unobserved cells
