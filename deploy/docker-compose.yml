# Generated from config/launch/sim.yaml by `mri launch config/launch/sim.yaml --compose`.
# Do not edit: change the launch file and generate again (tests/deploy checks that they agree).
# The same processes with the same arguments as `mri sim` runs natively, one container each, over
# UDP (containers share no /dev/shm) with a discovery server. See docs/deployment.md, "The simulation in containers".
version: "3.8"
x-mri: &mri
  image: mri:latest
  build: {context: .., dockerfile: deploy/docker/Dockerfile}
  environment:
    MRI_DOMAIN_ID: "${MRI_DOMAIN_ID:-0}"
    MRI_NAMESPACE: "${MRI_NAMESPACE:-/mri}"
    MRI_DDS_PROFILE: mri_lan
    MRI_QOS_FILE: /opt/mri/config/qos/mri_qos.xml
    ROS_DISCOVERY_SERVER: "discovery:11811"
  volumes:
    # The run's configs (mri sim --prepare) and what they name, at the same paths as on the host.
    - "${MRI_SIM_DIR:?set MRI_SIM_DIR to the folder of mri sim --prepare}:${MRI_SIM_DIR}"
    - "${MRI_SOURCE_DIR:?set MRI_SOURCE_DIR to the source tree}/config:${MRI_SOURCE_DIR}/config:ro"
    - "${MRI_SOURCE_DIR}/services/headset_gateway/web:${MRI_SOURCE_DIR}/services/headset_gateway/web:ro"
  networks: [mri]
services:
  discovery:
    <<: *mri
    command: [fastdds, discovery, -i, "0", -l, 0.0.0.0, -p, "11811"]
  mapping:
    <<: *mri
    command: ["mri_mapping", "--config", "${MRI_SIM_DIR}/config/mapping.yaml"]
    restart: on-failure
    depends_on: [discovery]
  planning:
    <<: *mri
    command: ["mri_planning", "--config", "${MRI_SIM_DIR}/config/planning.yaml"]
    restart: on-failure
    depends_on: [discovery]
  admittance:
    <<: *mri
    command: ["mri_admittance", "--config", "${MRI_SIM_DIR}/config/admittance.yaml"]
    restart: on-failure
    depends_on: [discovery]
    cap_add: [SYS_NICE]
    ulimits:
      rtprio: 80
  headset_gateway:
    <<: *mri
    command: ["mri_headset_gateway", "--config", "${MRI_SIM_DIR}/config/headset_gateway.yaml"]
    restart: on-failure
    depends_on: [discovery]
    ports:
      - "9090:9090"
  sim:
    <<: *mri
    command: ["mri_sim_drone", "--config", "${MRI_SIM_DIR}/config/sim.yaml"]
    restart: on-failure
    depends_on: [discovery]
  recorder:
    <<: *mri
    command: ["mri_sim_recorder", "--config", "${MRI_SIM_DIR}/config/recorder.yaml"]
    restart: on-failure
    depends_on: [discovery]
  person:
    <<: *mri
    command: ["mri_sim_person", "--config", "${MRI_SIM_DIR}/config/person.yaml"]
    restart: "no"
    depends_on: [discovery]
networks:
  mri: {}
