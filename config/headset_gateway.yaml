# The headset gateway (services/headset_gateway). Every key is optional; shown are the defaults.
dds:
  domain_id: 0
  namespace: /mri
log:
  level: info
headset_gateway:
  bind_address: 127.0.0.1         # the rosbridge WebSocket; 0.0.0.0 to serve a headset on the network
  port: 9090                      # 0: any free port (logged)
  token: ""                       # non-empty: clients connect with ?token=... (percent-encoded or not), send {"op":"auth","token":...} or rosauth's fields
  auth_max_skew_s: 30             # rosauth: its t within this of the gateway's clock
  max_frame_bytes: 4194304        # larger frames are refused with a status error; beyond 16x this the connection closes (1009)
  max_points: 200000              # spatial-mapping points per message; more are refused
  max_messages_per_s: 200         # per client
  max_queue: 64                   # per client outgoing frames; a slow client loses its own oldest
  max_queue_bytes: 33554432       # per client outgoing bytes, the same rule
  max_subscriptions: 64           # per client; more are refused
  force_rate_hz: 50               # headset/force at least this often while a headset streams its marker
  force_max_rate_hz: 250          # and at once on each marker or pinch, at most this often
  marker_timeout_s: 0.25          # no marker for this long (a link that dropped silently), pinched or not: no force
  sr_to_world:                    # T_SR^W: where the headset's spatial reference sits in W
    translation_m: [0, 0, 0]
    yaw_rad: 0
  marker_filter:                  # constant-acceleration Kalman filter on the marker
    jerk_density: 50.0            # m^2/s^5
    measurement_sigma_m: 0.005
    max_dt_s: 0.5
  marker_stamps:                  # header.stamp of each marker, mapped onto the gateway's clock
    window: 200                   # samples the clock offset is the minimum of (arrival - stamp)
    max_age_s: 0.25               # delayed more than this beyond the fastest delivery: refused as stale
    max_ahead_s: 0.05             # "arrived before it was stamped" by more than this: refused
    resync_after: 10              # refusals in a row: the headset's clock stepped, start again
  user_force:                     # F_usr = K_p (p_u - p) + K_d (v_u - v)
    stiffness_n_m: [30, 30, 30]
    damping_n_s_m: [8, 8, 8]
    max_force_n: 40
  web_root: ""                    # a folder served over HTTP at /
