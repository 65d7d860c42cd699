#!/bin/bash
# coop set-up: installs whatever Debian packages are missing (apt-get update runs only when
# something is missing), then configures and builds coop out of source in Release.
# Idempotent: a second run with nothing to do takes a few seconds.
#
#   launch_scripts/setup.sh                 # build into ./build
#   COOP_BUILD_DIR=/tmp/b launch_scripts/setup.sh
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${COOP_BUILD_DIR:-$ROOT/build}
JOBS=${COOP_JOBS:-$(nproc)}

PACKAGES=(
  build-essential cmake pkg-config
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools default-jre-headless
  libeigen3-dev libspdlog-dev libprotobuf-dev protobuf-compiler
  libgtest-dev libgmock-dev libbenchmark-dev
  zlib1g-dev gnuplot-nox
  iproute2 util-linux procps clang-format
  cyclonedds-tools  # ddsperf: the Cyclone DDS baseline of coopctl bench
)

missing=()
for pkg in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$pkg")
  fi
done

# Node.js + npm run the MCAP conformance test (the official @mcap/core reader). A machine that
# already has a node (e.g. a non-Debian build) keeps it; otherwise take Debian's.
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  for pkg in nodejs npm; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
  done
fi

if [ ${#missing[@]} -gt 0 ]; then
  echo "coop setup: installing ${missing[*]}"
  SUDO=()
  if [ "$(id -u)" != 0 ]; then
    command -v sudo >/dev/null || { echo "coop setup: run as root (or install sudo) to install packages" >&2; exit 1; }
    SUDO=(sudo)
  fi
  "${SUDO[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${SUDO[@]}" apt-get install -y -qq --no-install-recommends \
    "${missing[@]}"
fi

if [ ! -f "$BUILD/CMakeCache.txt" ]; then
  cmake -S "$ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release ${COOP_CMAKE_ARGS:-}
fi
cmake --build "$BUILD" -j "$JOBS"
echo "coop setup: build ready in $BUILD"
