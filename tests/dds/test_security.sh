#!/usr/bin/env bash
# DDS Security over real processes: the simulated drone and the admittance service run with
# authentication, access control and encryption on (deploy/security/make-pki.sh). Three intruders
# each publish user forces for 3 s, and not one sample reaches the admittance, which goes on holding:
#   - a participant without security (no certificate),
#   - one whose certificate a different CA signed (it claims to be the headset gateway),
#   - one with a valid certificate (the simulator's) whose permissions do not include headset/force.
# Then the real headset gateway identity publishes and the admittance takes control: the setup
# itself works, so the refusals above are the security's doing.
#   test_security.sh <build dir>
set -euo pipefail
build=$1
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
bin=$build/bin
scratch=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$scratch"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; grep -v "No key material" "$scratch/admittance.log" | tail -20 >&2; exit 1; }

"$root/deploy/security/make-pki.sh" "$scratch/pki" admittance sim headset_gateway > /dev/null
"$root/deploy/security/make-pki.sh" "$scratch/other_ca" headset_gateway > /dev/null
export MRI_DOMAIN_ID=${MRI_DOMAIN_ID:-64} MRI_NAMESPACE=/security_$$
MRI_SECURITY_DIR=$scratch/pki "$bin/mri_sim_drone" > "$scratch/sim.log" 2>&1 & pids+=($!)
MRI_SECURITY_DIR=$scratch/pki "$bin/mri_admittance" > "$scratch/admittance.log" 2>&1 & pids+=($!)
for i in $(seq 1 100); do grep -q "HOLD: no user force yet" "$scratch/admittance.log" && break; sleep 0.1; done
grep -q "HOLD: no user force yet" "$scratch/admittance.log" || fail "the secured admittance never started holding on odometry from the secured simulator"

intrude() {  # what, then the environment of the intruding peer
  local what=$1; shift
  env "$@" timeout 10 "$bin/mri_dds_peer" force --rate 50 --count 150 --wait-match 0 > "$scratch/peer.log" 2>&1 || true
  sleep 0.5
  if grep -q "control active" "$scratch/admittance.log"; then fail "$what got a force through to the admittance"; fi
  grep -q "HOLD: no user force yet" "$scratch/admittance.log" || fail "the admittance stopped holding after $what"
  echo "refused: $what"
}
intrude "a participant without security" MRI_SECURITY_DIR=
intrude "a certificate from another CA" MRI_SECURITY_DIR="$scratch/other_ca" MRI_SECURITY_IDENTITY=headset_gateway
intrude "a valid identity without permission to publish headset/force" MRI_SECURITY_DIR="$scratch/pki" MRI_SECURITY_IDENTITY=sim

MRI_SECURITY_DIR=$scratch/pki MRI_SECURITY_IDENTITY=headset_gateway timeout 15 "$bin/mri_dds_peer" force --rate 50 --count 150 --wait-match 1 > "$scratch/peer.log" 2>&1 ||
  fail "the headset gateway's identity could not publish: $(cat "$scratch/peer.log" | grep -v 'No key' | tail -3)"
for i in $(seq 1 30); do grep -q "control active" "$scratch/admittance.log" && break; sleep 0.1; done
grep -q "control active" "$scratch/admittance.log" || fail "the admittance did not take the gateway's force"
echo "accepted: the headset gateway's identity; DDS Security keeps the control path to its own"
