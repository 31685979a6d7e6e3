# The planning service (services/planning). Every key is optional; shown are the defaults.
dds:
  domain_id: 0
  namespace: /mri
log:
  level: info
planning:
  horizon_m: 3.0                  # radius of the local planning region around the drone
  region: sphere                  # sphere | disc (x, y at altitude_m)
  altitude_m: 0.8
  robot_radius_m: 0.2
  margin_m: 0.05                  # states keep robot_radius + margin from occupied voxels
  unknown_is_free: false          # true: unobserved space counts as free; false: plan in observed space, approach a goal in unobserved space as far as it allows
  time_budget_s: 0.2              # per plan; RRT* keeps improving the path until then
  stop_at_first_solution: false
  corridor_fallback: true         # RRT* found nothing in its budget but a corridor exists: fly the corridor
  range_m: 0.5                    # RRT* extension step
  guide_bias: 0.5                 # share of samples near the distance field's chain of free cells to the target (0: uniform); first paths through narrow gaps come much sooner
  guide_sigma_m: 0.1              # their spread about the chain, per axis
  guide_clearance_m: 0.6          # the chain prefers cells at least this far from obstacles: a wide door over a narrow gap
  max_spacing_m: 0.5              # setpoints P_Si at most this far apart
  goal_tolerance_m: 0.05
  geofence_min_m: [-20, -20, 0.0]
  geofence_max_m: [20, 20, 3.0]
  seed: 0                         # > 0: repeatable plans
  replan_period_s: 0.5
  reached_radius_m: 0.2
  deviation_m: 0.6                # farther from the path: the person is bypassing, planning pauses
  resume_m: 0.3                   # back within this of the path: planning resumes toward the goal
  update_rate_hz: 10
