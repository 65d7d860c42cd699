#!/bin/bash
# Measures /dev/shm and the participant ids of one domain over hundreds of kill -9's of an agent
# against a live peer (tests/integration/shm_kill_campaign.cpp). As root it runs in a private
# network namespace (only loopback) and on a private tmpfs at /dev/shm, so the figures are the
# campaign's alone and nothing is left behind. Extra arguments go to the tool, e.g.
#
#   launch_scripts/shm_kill_campaign.sh --kills 300 --domain 150
#   COOP_SHM_RECLAIM=0 launch_scripts/shm_kill_campaign.sh --kills 150   # without the reclaim
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${COOP_BUILD_DIR:-$ROOT/build}
TOOL=$BUILD/tests/integration/shm_kill_campaign
if [ ! -x "$TOOL" ]; then
  echo "$TOOL not built (cmake --build $BUILD --target shm_kill_campaign coop_monitor)" >&2
  exit 1
fi
if [ "$(id -u)" != 0 ]; then
  echo "needs root: a private network namespace and /dev/shm (the network rule)" >&2
  exit 1
fi
exec unshare -n sh -c 'ip link set lo up && exec "$@" --private-shm' sh "$TOOL" "$@"
