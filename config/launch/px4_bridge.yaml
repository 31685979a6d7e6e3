# The PX4 bridge as one more process of a launch. `mri sim --autopilot px4` adds it to sim.yaml's
# processes; on a board it runs beside the pipeline (deploy/systemd/mri-px4-bridge.service).
stop_timeout_s: 8
processes:
  - name: px4_bridge
    command: [mri_px4_bridge, --config, "${MRI_SIM_DIR}/config/px4_bridge.yaml"]
    restart: on-failure
    restart_delay_s: 0.1
    watchdog_s: 2
    console: false
