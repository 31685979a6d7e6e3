# The full simulation: every process of the pipeline plus the simulated drone, the scripted person
# and the recorder. `mri sim` writes each process's config into ${MRI_SIM_DIR}/config and runs this
# file; the same processes with the same arguments are what the companion board and the containers
# run. The person is required: when its script ends, everything stops. deploy/docker-compose.yml is
# generated from this file (mri launch config/launch/sim.yaml --compose).
stop_timeout_s: 8
processes:
  - name: mapping
    command: [mri_mapping, --config, "${MRI_SIM_DIR}/config/mapping.yaml"]
    restart: on-failure
    restart_delay_s: 0.1
    nice: 5                        # as on the board (deploy/systemd): perception yields to control
    watchdog_s: 5
    console: false
  - name: planning
    command: [mri_planning, --config, "${MRI_SIM_DIR}/config/planning.yaml"]
    restart: on-failure
    restart_delay_s: 0.1
    watchdog_s: 5
    console: false
  - name: admittance
    command: [mri_admittance, --config, "${MRI_SIM_DIR}/config/admittance.yaml"]
    restart: on-failure
    restart_delay_s: 0.1
    nice: -5                       # as on the board; needs CAP_SYS_NICE (root), else it stays at 0
    watchdog_s: 2
    console: false
  - name: headset_gateway
    command: [mri_headset_gateway, --config, "${MRI_SIM_DIR}/config/headset_gateway.yaml"]
    restart: on-failure
    restart_delay_s: 0.1
    watchdog_s: 5
    console: false
    publish: ["9090"]              # the headset's WebSocket and page, in a container
  - name: sim
    command: [mri_sim_drone, --config, "${MRI_SIM_DIR}/config/sim.yaml"]
    restart: on-failure
    watchdog_s: 5
    console: false
  - name: recorder
    command: [mri_sim_recorder, --config, "${MRI_SIM_DIR}/config/recorder.yaml"]
    restart: on-failure
    console: false
  - name: person
    command: [mri_sim_person, --config, "${MRI_SIM_DIR}/config/person.yaml"]
    required: true
