#!/usr/bin/env bash
# ROS 2 nodes find the pipeline with the shipped settings. One host as a network namespace with
# loopback and an Ethernet-like interface (a veth pair; nothing leaves the namespace), as a drone's
# companion board has: the planning service runs with its shipped config and transport profile,
# and tests/dds/ros2_peer.cpp, a participant made as rmw_fastrtps makes it, must see the node
# /<ns>/planning on ros_discovery_info, publish a goal, and hear on diagnostics that the planner
# took it; and, with the mapping service beside it, exchange large samples both ways (its 480 KB
# cloud of a wall in, local maps holding that wall back: the pipeline's own go by data sharing, a
# stock participant's by its transports):
#   - with Fast DDS's stock QoS and transports (UDPv4 multicast discovery and shared memory);
#   - as under ROS_LOCALHOST_ONLY=1 (UDPv4 on loopback only);
#   - with ROS_DISCOVERY_SERVER set, through a Fast DDS discovery server, on both sides.
#   test_ros2_discovery.sh <build dir>
set -euo pipefail
build=$1
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
bin=$build/bin
tag=$$
netns=mri_ros2_$tag
domain=${MRI_DOMAIN_ID:-64}
ns=/ros2_$tag
scratch=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  sleep 0.5
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done
  ip netns del "$netns" 2>/dev/null || true
  rm -rf "$scratch"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; for f in "$scratch"/*.log; do echo "== $f"; tail -20 "$f"; done >&2; exit 1; }

[ "$(id -u)" -eq 0 ] || fail "needs root for ip netns"
ip netns add "$netns" || fail "cannot create network namespace $netns"
ip -n "$netns" link set lo up
ip -n "$netns" link add eth0 type veth peer name eth0peer
ip -n "$netns" addr add 10.77.$(( tag % 200 )).1/24 dev eth0
ip -n "$netns" link set eth0 up
ip -n "$netns" link set eth0peer up
ip -n "$netns" route add default dev eth0
in_ns() { ip netns exec "$netns" env MRI_DOMAIN_ID="$domain" MRI_NAMESPACE="$ns" ROS_DOMAIN_ID="$domain" "$@"; }

start_planning() {  # extra environment as arguments; starts mapping too
  # A simple command, not the in_ns function: in the background a function runs in a subshell, and
  # $! would be the subshell's, so that stopping it left the planner running. ip netns exec and env
  # exec, so this $! is the planner's own.
  ip netns exec "$netns" env MRI_DOMAIN_ID="$domain" MRI_NAMESPACE="$ns" ROS_DOMAIN_ID="$domain" "$@" \
    "$bin/mri_planning" --config "$root/config/planning.yaml" > "$scratch/planning.log" 2>&1 &
  planning=$!
  pids+=("$planning")
  # Mapping with the shipped config (which keeps no map on disk: each start is a fresh, empty map).
  ip netns exec "$netns" env MRI_DOMAIN_ID="$domain" MRI_NAMESPACE="$ns" ROS_DOMAIN_ID="$domain" "$@" \
    "$bin/mri_mapping" --config "$root/config/mapping.yaml" > "$scratch/mapping.log" 2>&1 &
  mapping=$!
  pids+=("$mapping")
}
stop_planning() {
  kill "$planning" "$mapping" 2>/dev/null || true
  wait "$planning" 2>/dev/null || true
  wait "$mapping" 2>/dev/null || true
}

# check <label> <peer mode> [env...]: the peer saw the node, and the planner took its goal.
check() {
  local label=$1 mode=$2
  shift 2
  in_ns env "$@" "$bin/ros2_peer" "$mode" "$ns" 20 > "$scratch/peer_$label.out" 2> "$scratch/peer_$label.log" || fail "$label: ros2_peer failed"
  python3 - "$scratch/peer_$label.out" "$ns" "$label" <<'PY' || fail "$label: $(cat "$scratch/peer_$label.out")"
import json, sys
out, ns, label = sys.argv[1:]
j = json.loads(open(out).read().strip().splitlines()[-1])
problems = []
if ns + "/planning" not in j["nodes"]: problems.append(f"node {ns}/planning not in ros_discovery_info ({j['nodes']})")
if "planning" not in j["services"]: problems.append(f"no diagnostics from planning ({j['services']})")
if j["planner_goals"] < 1: problems.append("the planner counted no goal: the peer's goal did not reach it")
if j["local_maps_with_wall"] < 1: problems.append("no local map from mapping held the peer's wall: its cloud or the map did not get through")
if problems:
    print(label + ": " + "; ".join(problems), file=sys.stderr)
    sys.exit(1)
print(f"{label}: nodes {j['nodes']}, the planner took {j['planner_goals']} goal(s), {j['local_maps_with_wall']} local map(s) held the peer's wall")
PY
}

start_planning
check stock stock
check localhost localhost
stop_planning

# Through a discovery server: the service and the peer both follow ROS_DISCOVERY_SERVER.
in_ns fastdds discovery -i 0 -l 127.0.0.1 -p 11811 > "$scratch/server.log" 2>&1 &
pids+=("$!")
start_planning ROS_DISCOVERY_SERVER=127.0.0.1:11811
check discovery_server stock ROS_DISCOVERY_SERVER=127.0.0.1:11811
stop_planning
echo "PASS: a stock ROS 2 participant, a localhost-only one and one through a discovery server each saw $ns/planning and sent it a goal it took, and got local maps of the cloud it sent mapping"
