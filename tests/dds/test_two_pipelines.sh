#!/usr/bin/env bash
# Two complete pipelines on one DDS domain, one per drone, kept apart by their namespaces: each
# runs mapping, planning, admittance, the headset gateway and a simulated drone. Drone A hovers at
# (0, 0, 0.8), drone B at (6, 4, 1.2). Every odometry and setpoint sample seen in a namespace comes
# from that namespace's drone, and every service status there carries one of its own process ids.
#   test_two_pipelines.sh <build dir>
set -euo pipefail
build=$1
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
bin=$build/bin
scratch=$(mktemp -d)
pids=()
cleanup() {
  local rc=$?
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  if [ "$rc" -ne 0 ]; then for f in "$scratch"/*.log; do echo "--- $(basename "$f") (last 15 lines)"; tail -n 15 "$f"; done; fi
  rm -rf "$scratch"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
export MRI_DOMAIN_ID=${MRI_DOMAIN_ID:-62}
declare -A start=([A]="0 0 0.8" [B]="6 4 1.2")
declare -A own_pids

for p in A B; do
  read -r x y z <<< "${start[$p]}"
  cat > "$scratch/$p.scenario.yaml" <<YAML
world:
  boxes: [{center_m: [$(( ${x%.*} + 3 )), $y, 1], size_m: [1, 1, 2]}]
drone: {start_m: [$x, $y, $z]}
YAML
  echo "sim: {scenario: $scratch/$p.scenario.yaml}" > "$scratch/$p.sim.yaml"
  echo "headset_gateway: {port: 0}" > "$scratch/$p.gateway.yaml"
  for cmd in "mri_mapping --config $root/config/mapping.yaml" "mri_planning --config $root/config/planning.yaml" \
             "mri_admittance --config $root/config/admittance.yaml" "mri_headset_gateway --config $scratch/$p.gateway.yaml" \
             "mri_sim_drone --config $scratch/$p.sim.yaml"; do
    set -- $cmd
    MRI_NAMESPACE=/pipeline_${p}_$$ "$bin/$1" "${@:2}" > "$scratch/$p.$1.log" 2>&1 &
    pids+=($!)
    own_pids[$p]="${own_pids[$p]:-} $!"
  done
done

# The first position x of every sample (odometry: pose.pose.position; setpoint: position).
xs() { awk '/position:/ { want = 1; next } want && /x:/ { print $2; want = 0 }'; }
for p in A B; do
  read -r x0 _ _ <<< "${start[$p]}"
  ns=/pipeline_${p}_$$
  for topic in robot/odometry control/setpoint; do
    values=$("$bin/mri" topic echo "$topic" --namespace "$ns" --count 50 --wait 30 | xs)
    n=$(wc -l <<< "$values")
    [ "$n" -ge 50 ] || fail "$p: only $n samples of $topic"
    bad=$(awk -v x0="$x0" '{ d = $1 - x0; if (d < 0) d = -d; if (d > 1.0) print }' <<< "$values" | wc -l)
    [ "$bad" -eq 0 ] || fail "$p: $bad of $n $topic samples are not from drone $p (x0 = $x0)"
    echo "$p: $n samples of $topic, all from drone $p"
  done
  # Service statuses: five services, each with a pid of this pipeline.
  statuses=$("$bin/mri" topic echo diagnostics --namespace "$ns" --count 20 --wait 30)
  seen=$(awk -F': ' '/^pid:/ { print $2 }' <<< "$statuses" | sort -u)
  for pid in $seen; do
    [[ " ${own_pids[$p]} " == *" $pid "* ]] || fail "$p: a status from pid $pid, which is not one of its processes (${own_pids[$p]})"
  done
  names=$(awk -F"'" '/^service:/ { print $2 }' <<< "$statuses" | sort -u | wc -l)
  [ "$names" -eq 5 ] || fail "$p: statuses of $names services, expected 5"
  echo "$p: statuses from its own 5 processes only"
done
echo "two pipelines on domain $MRI_DOMAIN_ID never saw each other's samples"
