#!/usr/bin/env bash
# Installs every Debian 12 package MRI needs to build, test and run.
# Idempotent: when everything is present it only checks and returns.
set -euo pipefail

PACKAGES=(
  # toolchain
  build-essential cmake ninja-build ccache pkg-config git python3
  # DDS
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  # algorithms
  libeigen3-dev liboctomap-dev libdynamicedt3d-dev libompl-dev libode-dev libpcl-dev
  # config, logging, service plumbing
  libyaml-cpp-dev libsystemd-dev nlohmann-json3-dev libboost-dev libboost-system-dev
  # the gateway's rosauth MAC (SHA-512)
  libssl-dev
  # MCAP recordings: CRC-32 (zlib), zstd and lz4 chunk compression
  zlib1g-dev libzstd-dev liblz4-dev
  # tests and benchmarks (gdb: the launcher logs the stacks of a process that hangs)
  libgtest-dev libgmock-dev libbenchmark-dev gdb
  # fuzzing (libFuzzer, AddressSanitizer, UndefinedBehaviorSanitizer)
  clang libclang-rt-14-dev
  # deployment checks and multi-host tests
  systemd docker-compose iproute2 openssl procps
  # the headset page's browser test
  chromium
)
# Node.js and npm (the headset page's packages and the roslib test client): the machine's own Node 20
# when present, Debian's otherwise.
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then PACKAGES+=(nodejs npm); fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
echo "install-deps: done"
