# The PX4 bridge (services/px4_bridge): control/setpoint to PX4's offboard interface, PX4's odometry
# and status back. It speaks to the DDS side of PX4's uXRCE-DDS agent (MicroXRCEAgent) on the same
# domain. Message layouts are PX4 v1.16's. Every key is optional; shown are the defaults.
dds:
  domain_id: 0
  namespace: /mri
log:
  level: info
px4_bridge:
  px4_namespace: ""                     # uxrce_dds_client -n / UXRCE_DDS_NS: "" is rt/fmu/..., /px4_1 is rt/px4_1/fmu/...
  vehicle_status_topic: fmu/out/vehicle_status_v1   # PX4 v1.16 (v1.15: fmu/out/vehicle_status)
  vehicle_odometry_topic: fmu/out/vehicle_odometry
  setpoint_timeout_s: 0.3               # no control/setpoint for this long: OffboardControlMode stops
  proof_of_life_period_s: 0.1           # OffboardControlMode at 10 Hz while setpoints are fresh (PX4 needs >= 2 Hz)
  status_timeout_s: 2.0                 # no VehicleStatus for this long: diagnostics say PX4 is silent
  time_sync_window: 200                 # odometry samples for PX4-clock-to-pipeline-clock offset
  request_offboard: false               # true: ask PX4 for offboard once setpoints stream (else the pilot switches)
  request_arm: false                    # true: ask PX4 to arm once setpoints stream (else the pilot arms)
  request_after_s: 1.0                  # setpoints must stream this long before a request (PX4 wants the stream first)
  request_period_s: 1.0                 # repeat a request this often until PX4 reports the state
  max_requests: 10                      # per stream of setpoints
  target_system: 1                      # MAVLink ids in VehicleCommand
  target_component: 1
  source_system: 1
  source_component: 1
