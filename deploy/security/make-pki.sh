#!/usr/bin/env bash
# Makes the DDS Security material of one MRI installation (run it again to add identities: the CA
# and existing keys are kept):
#   ca.cert.pem / ca.key.pem            the certificate authority (identities and permissions)
#   <name>.cert.pem / <name>.key.pem    one identity per service and per headset gateway
#   governance.p7s                      the domain's rules, signed by the CA
#   <name>.permissions.p7s              what each identity may publish and subscribe, signed
# Each service may publish only its own topics (the table in publishes() below): the gateway alone
# publishes headset/force and planning/goal, only admittance publishes control/setpoint.
#   make-pki.sh <out dir> [name ...]    (default names: every service of the pipeline)
# Switch security on with dds.security_dir (or MRI_SECURITY_DIR) pointing at <out dir>.
set -euo pipefail
out=${1:?usage: make-pki.sh <out dir> [name ...]}
shift
names=("$@")
[ ${#names[@]} -gt 0 ] || names=(mapping planning admittance headset_gateway sim recorder person px4_bridge foxglove_bridge tools)
mkdir -p "$out"
cd "$out"
days=3650
subject() { echo "/C=US/O=MRI/CN=$1"; }

if [ ! -f ca.key.pem ]; then
  openssl ecparam -name prime256v1 -genkey -noout -out ca.key.pem
  openssl req -new -x509 -key ca.key.pem -out ca.cert.pem -days $days -subj "$(subject "MRI CA")" \
    -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature" 2>/dev/null
fi

# Topics each identity publishes, relative to the namespace. Permissions match them as rt/*/<topic>,
# and '*' stops at '/', so the namespace is one level (/mri, /drone1), as everywhere in MRI.
# PX4's topics (/fmu/...) live outside the pipeline's namespace: they match as rt/fmu/... (PX4
# without a namespace) and rt/*/fmu/... (one level, as uxrce_dds_client -n px4_1 gives).
publishes() {
  case $1 in
    mapping) echo "map/local map/voxels map/mesh map/mesh_marker map/octomap" ;;
    planning) echo "planning/path planning/status" ;;
    admittance) echo "control/setpoint control/state" ;;
    person) echo "sim/events" ;;
    headset_gateway*) echo "headset/force planning/goal control/mode map/command headset/points headset/pose" ;;
    sim) echo "robot/odometry robot/points sim/ground_truth /fmu/out/vehicle_odometry /fmu/out/vehicle_status_v1" ;;
    foxglove_bridge*) echo "planning/goal control/mode map/command" ;;
    px4_bridge) echo "robot/odometry /fmu/in/trajectory_setpoint /fmu/in/offboard_control_mode /fmu/in/vehicle_command" ;;
    tools) echo "map/command /fmu/in/vehicle_command" ;;
    bench) echo "* */* */*/*" ;;  # the latency benchmark's two processes: every topic
    *) echo "" ;;
  esac
}

# Protection: discovery and liveliness encrypted; every topic's data and its submessages (metadata)
# encrypted and authenticated, so every sample is integrity-checked per submessage. The whole-message
# RTPS protection stays NONE: with it, Fast DDS 2.9.1 aborts on an assertion in
# add_statistics_submessage (RTPSStatisticsMessages.hpp:100) when a large sample is fragmented, and
# it adds nothing the submessage protection does not already give the topics.
cat > governance.xml <<'XML'
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
XML
openssl smime -sign -in governance.xml -text -out governance.p7s -signer ca.cert.pem -inkey ca.key.pem

for name in "${names[@]}"; do
  if [ ! -f "$name.key.pem" ]; then
    openssl ecparam -name prime256v1 -genkey -noout -out "$name.key.pem"
    openssl req -new -key "$name.key.pem" -out "$name.csr" -subj "$(subject "$name")" 2>/dev/null
    openssl x509 -req -in "$name.csr" -CA ca.cert.pem -CAkey ca.key.pem -CAcreateserial -out "$name.cert.pem" -days $days 2>/dev/null
    rm -f "$name.csr"
  fi
  topics=""
  for t in $(publishes "$name") diagnostics; do
    case $t in
      /*) topics+="<topic>rt$t</topic><topic>rt/*$t</topic>" ;;
      *) topics+="<topic>rt/*/$t</topic>" ;;
    esac
  done
  # Every participant says which ROS 2 node it is, as SROS2's permissions let every enclave do.
  topics+="<topic>ros_discovery_info</topic>"
  cat > "$name.permissions.xml" <<XML
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$name">
      <subject_name>CN=$name,O=MRI,C=US</subject_name>
      <validity><not_before>2020-01-01T00:00:00</not_before><not_after>2040-01-01T00:00:00</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>232</max></id_range></domains>
        <publish><topics>$topics</topics></publish>
        <subscribe><topics><topic>*</topic></topics></subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
XML
  openssl smime -sign -in "$name.permissions.xml" -text -out "$name.permissions.p7s" -signer ca.cert.pem -inkey ca.key.pem
done
chmod 600 ./*.key.pem
echo "DDS Security material for ${names[*]} in $out"
