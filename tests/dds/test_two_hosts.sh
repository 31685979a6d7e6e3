#!/usr/bin/env bash
# The pipeline over two hosts: network namespaces on two subnets joined by a router, so unicast
# crosses and multicast does not (without ROS_DISCOVERY_SERVER the same run cannot discover).
# The drone host runs mapping, planning, admittance and the simulated drone; the ground host runs
# the Fast DDS discovery server, the headset gateway and a headset (the scripted person). Discovery
# goes through the server; data crosses the link over UDP. The namespaces share this machine's
# /dev/shm, so the test uses the UDP-only profile mri_lan: shared memory would cross between the
# "hosts" without the network (a board runs mri_net: shared memory inside, UDP to the others).
# It shows the whole flow across the link:
#   - clouds to the map: the drone's camera feeds mapping on the drone host, and the headset's
#     spatial points cross from the ground to it;
#   - a force to setpoints: the headset's pinch and drag cross to admittance, and the drone moves;
#   - the map to a client: the voxels, drone's and headset's, reach the headset through the gateway.
#   test_two_hosts.sh <build dir>
set -euo pipefail
build=$1
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
bin=$build/bin
tag=$$
ns_drone=mri_drone_$tag ns_ground=mri_ground_$tag ns_router=mri_router_$tag
net=$(( 10 + tag % 100 * 2 ))
drone_net=10.231.$net ground_net=10.231.$(( net + 1 ))
drone_ip=$drone_net.1 ground_ip=$ground_net.1
scratch=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  sleep 1
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done
  for ns in "$ns_drone" "$ns_ground" "$ns_router"; do ip netns del "$ns" 2>/dev/null || true; done
  rm -rf "$scratch"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; for f in "$scratch"/*.log; do echo "== $f"; tail -20 "$f"; done >&2; exit 1; }

[ "$(id -u)" -eq 0 ] || fail "needs root for ip netns"
# Two hosts on two subnets joined by a router, as a drone and a ground station on different Wi-Fi
# segments: unicast is routed, multicast is not (no multicast router), so SPDP multicast cannot
# find the other host and discovery must go through the discovery server.
for ns in "$ns_drone" "$ns_ground" "$ns_router"; do ip netns add "$ns" || fail "cannot create network namespace $ns"; done
ip link add "vd$tag" type veth peer name "rd$tag"
ip link add "vg$tag" type veth peer name "rg$tag"
ip link set "vd$tag" netns "$ns_drone"
ip link set "vg$tag" netns "$ns_ground"
ip link set "rd$tag" netns "$ns_router"
ip link set "rg$tag" netns "$ns_router"
ip -n "$ns_drone" addr add "$drone_ip/24" dev "vd$tag"
ip -n "$ns_ground" addr add "$ground_ip/24" dev "vg$tag"
ip -n "$ns_router" addr add "$drone_net.254/24" dev "rd$tag"
ip -n "$ns_router" addr add "$ground_net.254/24" dev "rg$tag"
for ns in "$ns_drone" "$ns_ground" "$ns_router"; do ip -n "$ns" link set lo up; done
ip -n "$ns_drone" link set "vd$tag" up
ip -n "$ns_ground" link set "vg$tag" up
ip -n "$ns_router" link set "rd$tag" up
ip -n "$ns_router" link set "rg$tag" up
ip -n "$ns_drone" route add default via "$drone_net.254"
ip -n "$ns_ground" route add default via "$ground_net.254"
ip netns exec "$ns_router" sysctl -qw net.ipv4.ip_forward=1

# A small world: a room with a crate ahead of the drone, the person at the back.
cat > "$scratch/scenario.yaml" <<YAML
name: two_hosts
world:
  walls:
    - {from_m: [-2, -2], to_m: [4, -2]}
    - {from_m: [4, -2], to_m: [4, 2]}
    - {from_m: [4, 2], to_m: [-2, 2]}
    - {from_m: [-2, 2], to_m: [-2, -2]}
  boxes:
    - {center_m: [2.5, 0, 0.6], size_m: [0.6, 0.8, 1.2], name: crate}
drone:
  start_m: [0, 0, 0.8]
person:
  headset:
    position_m: [-1.5, -1.2, 1.6]
    yaw_rad: 0.4
  sr_to_world: {translation_m: [-1.5, -1.5, 0], yaw_rad: 0.2}
  spatial_mapping: {rate_hz: 2}
  script:
    - {wait_s: 4}
    - {grab: true}
    - {drag_by_m: [0.6, 0, 0], duration_s: 3}
    - {wait_s: 5}
    - {release: true}
    - {wait_s: 1}
YAML
port=$(( 20000 + tag % 20000 ))
cat > "$scratch/gateway.yaml" <<YAML
headset_gateway: {port: $port}
YAML
cat > "$scratch/sim.yaml" <<YAML
sim: {scenario: $scratch/scenario.yaml}
YAML
cat > "$scratch/person.yaml" <<YAML
person: {scenario: $scratch/scenario.yaml, port: $port}
YAML

export MRI_DOMAIN_ID=$(( 150 + tag % 20 )) MRI_NAMESPACE=/two_hosts_$tag MRI_DDS_PROFILE=mri_lan
export MRI_QOS_FILE=$root/config/qos/mri_qos.xml ROS_DISCOVERY_SERVER=$ground_ip:11811
on() { local ns=$1 name=$2; shift 2; ip netns exec "$ns" "$@" > "$scratch/$name.log" 2>&1 & pids+=($!); }

# The server binary itself rather than `fastdds discovery`, the Python wrapper that starts it: killing
# the wrapper at the end left the server running.
on "$ns_ground" discovery fast-discovery-server -i 0 -l "$ground_ip" -p 11811
sleep 1
on "$ns_drone" mapping "$bin/mri_mapping" --config "$root/config/mapping.yaml"
on "$ns_drone" planning "$bin/mri_planning" --config "$root/config/planning.yaml"
on "$ns_drone" admittance "$bin/mri_admittance" --config "$root/config/admittance.yaml"
on "$ns_drone" sim "$bin/mri_sim_drone" --config "$scratch/sim.yaml"
on "$ns_ground" gateway "$bin/mri_headset_gateway" --config "$scratch/gateway.yaml"
sleep 2
status=0
timeout 60 ip netns exec "$ns_ground" "$bin/mri_sim_person" --config "$scratch/person.yaml" > "$scratch/person.log" 2>&1 || status=$?
[ $status -eq 0 ] || fail "the headset's script ended with status $status"

last=$(grep "drone at" "$scratch/person.log" | tail -1)
echo "headset's last view: $last"
x=$(sed -n 's/.*drone at (\([-0-9.e]*\),.*/\1/p' <<< "$last")
voxels=$(sed -n 's/.*map: \([0-9]*\) voxels.*/\1/p' <<< "$last")
headset=$(sed -n 's/.*voxels (\([0-9]*\) seen by the headset).*/\1/p' <<< "$last")
awk -v x="$x" 'BEGIN { exit !(x > 0.3) }' || fail "the drone did not follow the drag across the link (x = $x)"
# Of the order the README reports (about 21 000 voxels, 15 500 of them the headset's): half of it.
[ "${voxels:-0}" -ge 10000 ] || fail "the map did not reach the headset: ${voxels:-0} voxels, fewer than 10 000"
[ "${headset:-0}" -ge 7000 ] || fail "the headset's spatial points did not reach the map on the drone host: ${headset:-0} voxels, fewer than 7 000"
grep -q "UDPv4:\[$ground_ip\]:11811" "$scratch/discovery.log" || fail "the discovery server did not listen on the ground host"
echo "two hosts: the drone flew to x = $x m on a force from the ground; $voxels voxels ($headset from the headset) reached the headset"

# The control case: the same link without a discovery server. A setpoint publisher on the drone host
# with stock multicast discovery is found by a reader on the drone host, and never by one on the
# ground host, because multicast does not cross the router.
plain=(env -u ROS_DISCOVERY_SERVER MRI_NAMESPACE=/control_$tag)
on "$ns_drone" control_peer "${plain[@]}" "$bin/mri_dds_peer" setpoint --rate 50 --count 0
ip netns exec "$ns_drone" "${plain[@]}" "$bin/mri" topic echo control/setpoint --count 3 --wait 10 > "$scratch/control_same_host.log" 2>&1 ||
  fail "without a discovery server, a reader on the drone host did not find the drone host's writer"
if ip netns exec "$ns_ground" "${plain[@]}" "$bin/mri" topic echo control/setpoint --count 1 --wait 10 > "$scratch/control_other_host.log" 2>&1; then
  fail "without a discovery server, the ground host discovered the drone host's writer"
fi
grep -q "no writer of /control_$tag/control/setpoint" "$scratch/control_other_host.log" ||
  fail "the ground host's reader failed for another reason: $(cat "$scratch/control_other_host.log")"
echo "without the discovery server: found on the drone host, never from the ground host in 10 s"
