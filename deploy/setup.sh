#!/usr/bin/env bash
# Everything before running: the Debian packages, the pinned npm packages (the headset page's
# three.js, the test clients), configure and an incremental build.
# Environment: MRI_BUILD_DIR (default build/), MRI_JOBS (default: number of cores).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${MRI_BUILD_DIR:-$root/build}
jobs=${MRI_JOBS:-$(nproc)}

echo "==> dependencies"
"$root/deploy/install-deps.sh"
echo "==> npm packages (pinned by package-lock.json)"
for dir in services/headset_gateway/web tests/dds/node; do
  if [ ! -d "$root/$dir/node_modules" ] || [ "$root/$dir/package-lock.json" -nt "$root/$dir/node_modules" ]; then
    (cd "$root/$dir" && npm ci --no-audit --no-fund --loglevel=error) && touch "$root/$dir/node_modules"
  fi
done
echo "==> configure ($build)"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
echo "==> build ($jobs jobs)"
start=$(date +%s)
cmake --build "$build" -j "$jobs"
echo "==> build took $(( $(date +%s) - start )) s"
