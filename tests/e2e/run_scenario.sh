#!/usr/bin/env bash
# Runs one scenario exactly as a user does (mri sim <scenario>) and checks that the report was
# written. The scenario's own pass criteria decide mri sim's exit status, and so this test's.
#   run_scenario.sh <bin dir> <scenario> <output dir> [secured|px4|faults|load]
# secured: every process runs with DDS Security on, from material made for the run, and authenticates
# every other one.
# px4: the simulated drone stands in for PX4 and the PX4 bridge flies it (mri sim --autopilot px4).
# load: the drone's camera at twice its rate and twice its points, and 10 extra WebSocket clients
# that watch the map (tests/dds/node/map_clients.mjs); the scenario must still pass.
# faults: the scenario kills processes; afterwards no data-sharing segment in /dev/shm may be left
# that no live process maps (the launcher cleans what a killed process leaves).
set -u
bin_dir=$1 scenario=$2 out=$3 mode=${4:-}
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
rm -rf "$out"
if [ "$mode" = secured ]; then
  "$root/deploy/security/make-pki.sh" "$out.pki" > /dev/null || exit 1
  export MRI_SECURITY_DIR=$out.pki
fi
extra=(--port 0)
[ "$mode" = px4 ] && extra+=(--autopilot px4)
clients=""
if [ "$mode" = load ]; then
  port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
  extra=(--port "$port" --set sim.camera_rate_hz=30 --set sim.camera.width=640)
  node "$root/tests/dds/node/map_clients.mjs" "$port" "${MRI_NAMESPACE:-/mri}" 10 > "$out.clients.log" 2>&1 &
  clients=$!
fi
# MRI_SIM_ARGS: more mri sim options for this run (say --set admittance.loop_priority=0).
read -r -a more <<< "${MRI_SIM_ARGS:-}"
"$bin_dir/mri" sim "$scenario" --out "$out" "${extra[@]}" "${more[@]}"
status=$?
if [ -n "$clients" ]; then
  kill -TERM "$clients" 2>/dev/null
  wait "$clients" 2>/dev/null
  cat "$out.clients.log"
  grep -q "map_clients: 10 connections" "$out.clients.log" || { echo "e2e: $scenario: the 10 map clients did not all connect" >&2; status=1; }
fi
for f in report.json report.html recording.mcap sim.log; do
  if [ ! -s "$out/$f" ]; then
    echo "e2e: $scenario wrote no $f" >&2
    exit 1
  fi
done
if [ "$mode" = secured ]; then
  # Every process of the pipeline ran with its own identity and authenticated every other one (a
  # process logs "DDS Security: authenticated <name>" once the handshake with <name> is done).
  names="mapping planning admittance headset_gateway sim recorder person"
  for name in $names; do
    if ! grep -F "DDS Security on: identity $name," "$out/sim.log" > /dev/null; then
      echo "e2e: $scenario: $name did not run with DDS Security on" >&2
      status=1
    fi
    for other in $names; do
      [ "$other" = "$name" ] && continue
      if ! grep -F "[$name] " "$out/sim.log" | grep -F "DDS Security: authenticated $other" > /dev/null; then
        echo "e2e: $scenario: $name never authenticated $other" >&2
        status=1
      fi
    done
  done
fi
if [ "$mode" = px4 ]; then
  # The drone flew in PX4's offboard mode, entered on the bridge's request, on PX4's topics.
  for line in "PX4 stand-in: OFFBOARD" "px4_bridge: setpoints flowing: proof of life on" "px4_bridge: PX4 mode OFFBOARD (14)"; do
    if ! grep -F "$line" "$out/sim.log" > /dev/null; then
      echo "e2e: $scenario: sim.log lacks '$line'" >&2
      status=1
    fi
  done
fi
if [ "$mode" = faults ]; then
  sleep 6  # the clean spares segments younger than 5 s
  mapped=$(cat /proc/[0-9]*/maps 2>/dev/null | grep -o 'fast_datasharing_[^ ]*' | sort -u || true)
  stale=0
  for f in /dev/shm/fast_datasharing_*; do
    [ -e "$f" ] || continue
    grep -qxF "$(basename "$f")" <<< "$mapped" || stale=$((stale + 1))
  done
  if [ $stale -gt 0 ]; then
    echo "e2e: $scenario: $stale data-sharing segments left in /dev/shm that no process maps" >&2
    status=1
  fi
  grep -F "fault at" "$out/sim.log" | sed 's/^/e2e: /'
fi
# The report's own verdict (its top-level "pass"), not any check's.
python3 -c 'import json, sys; sys.exit(0 if json.load(open(sys.argv[1])).get("pass") is True else 1)' "$out/report.json" ||
  { echo "e2e: $scenario: report.json does not say pass" >&2; status=1; }
if [ $status -ne 0 ]; then
  # What the services themselves warned about (holds, stale inputs, unmatched topics), which the
  # person's progress lines at the end of sim.log do not show.
  echo "e2e: $scenario: the services' warnings and errors, last 40:" >&2
  grep -E '^\[[a-z_0-9]+\] ([0-9:.]+ (warn|error) |.*(Error|Warning)\])' "$out/sim.log" | grep -v '^\[person\]' | tail -40 |
    sed 's/^/e2e:   /' >&2
  echo "e2e: $scenario failed; see $out/report.html and $out/sim.log" >&2
fi
exit $status
