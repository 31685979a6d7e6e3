# The MRI services in a container: a build stage with the whole toolchain, and a slim runtime with
# only the shared libraries the binaries load, the QoS profiles and the headset page.
#   docker build -f deploy/docker/Dockerfile -t mri:latest .
# deploy/docker-compose.yml runs one container per process of the simulation.
FROM debian:12 AS build
ENV DEBIAN_FRONTEND=noninteractive
COPY deploy/install-deps.sh /src/deploy/install-deps.sh
RUN /src/deploy/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY . /src
RUN cmake -S /src -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release \
 && cmake --build /build --target mri mri_mapping mri_planning mri_admittance mri_headset_gateway \
      mri_px4_bridge mri_sim_drone mri_sim_person mri_sim_recorder

FROM debian:12-slim AS runtime
ENV DEBIAN_FRONTEND=noninteractive
# The libraries `ldd` lists for the binaries, and fastdds-tools for the discovery server.
RUN apt-get update && apt-get install -y --no-install-recommends \
      libfastrtps2.9 libfastcdr1 libfoonathan-memory0.7.2 libtinyxml2-9 libssl3 \
      liboctomap1.9 libompl16 libode8 libccd2 \
      libpcl-common1.13 libpcl-filters1.13 libpcl-kdtree1.13 libpcl-octree1.13 libpcl-sample-consensus1.13 libpcl-search1.13 \
      libboost-filesystem1.74.0 libboost-serialization1.74.0 libyaml-cpp0.7 libsystemd0 libgomp1 \
      fastdds-tools python3 \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --create-home --home-dir /var/lib/mri mri
COPY --from=build /build/bin/mri /build/bin/mri_mapping /build/bin/mri_planning /build/bin/mri_admittance \
     /build/bin/mri_headset_gateway /build/bin/mri_px4_bridge /build/bin/mri_sim_drone /build/bin/mri_sim_person \
     /build/bin/mri_sim_recorder /usr/local/bin/
COPY config /opt/mri/config
COPY services/headset_gateway/web /opt/mri/web
ENV MRI_QOS_FILE=/opt/mri/config/qos/mri_qos.xml MRI_DDS_PROFILE=mri_lan MRI_CONFIG_DIR=/opt/mri/config MRI_WEB_DIR=/opt/mri/web
USER mri
WORKDIR /var/lib/mri
