#!/usr/bin/env bash
# The containers' simulation, checked without a container engine: deploy/docker-compose.yml is what
# `mri launch config/launch/sim.yaml --compose` generates (so the compose file and the native launch
# never drift apart), docker-compose validates it, and it holds one service per launched process
# plus the discovery server, with the gateway's port published.
#   test_compose.sh <build dir>
set -euo pipefail
build=$1
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
fail() { echo "FAIL: $*" >&2; exit 1; }
cd "$root"
generated=$(mktemp)
trap 'rm -f "$generated"' EXIT
"$build/bin/mri" launch config/launch/sim.yaml --compose > "$generated"
diff -u deploy/docker-compose.yml "$generated" >&2 ||
  fail "deploy/docker-compose.yml is not what the launch file gives: run build/bin/mri launch config/launch/sim.yaml --compose > deploy/docker-compose.yml"
export MRI_SIM_DIR=/tmp/mri-sim MRI_SOURCE_DIR=$root
docker-compose -f deploy/docker-compose.yml config -q || fail "docker-compose rejects deploy/docker-compose.yml"
services=$(docker-compose -f deploy/docker-compose.yml config --services | sort | tr '\n' ' ')
expected=$( (echo discovery; awk '/^  - name:/ { print $3 }' config/launch/sim.yaml) | sort | tr '\n' ' ')
[ "$services" = "$expected" ] || fail "services '$services', expected '$expected'"
resolved=$(docker-compose -f deploy/docker-compose.yml config)  # whole, not piped into grep -q (SIGPIPE under pipefail)
grep -q "published: 9090\|9090:9090" <<< "$resolved" || fail "the gateway's port is not published"
[ -f deploy/docker/Dockerfile ] || fail "no Dockerfile"
grep -q "^FROM debian:12 AS build" deploy/docker/Dockerfile && grep -q "^FROM debian:12-slim AS runtime" deploy/docker/Dockerfile ||
  fail "the Dockerfile is not a Debian 12 build stage with a slim runtime"
echo "compose file: generated from the launch file, valid, services: $services"
