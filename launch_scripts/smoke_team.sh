#!/bin/bash
# The smoke main job (until the team scenario lands): two heartbeat agents and a monitor on one
# DDS domain. The monitor prints, every second, each agent's rate, sequence gaps, one-way
# latency and liveliness. Ctrl-C (or SIGTERM) stops all three cleanly.
#
#   launch_scripts/smoke_team.sh [--domain N] [--profile NAME] [--duration S]
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${COOP_BUILD_DIR:-$ROOT/build}
DOMAIN=0
PROFILE=${COOP_PROFILE:-coop_local}
DURATION=0
while [ $# -gt 0 ]; do
  case $1 in
    --domain) DOMAIN=$2; shift 2 ;;
    --profile) PROFILE=$2; shift 2 ;;
    --duration) DURATION=$2; shift 2 ;;
    *) echo "usage: $0 [--domain N] [--profile NAME] [--duration S]" >&2; exit 2 ;;
  esac
done

COMMON=(--domain "$DOMAIN" --profile "$PROFILE" --exit-with-parent)
pids=()
stop() {
  trap - INT TERM
  kill -TERM "${pids[@]}" 2>/dev/null || true
  rc=0
  for p in "${pids[@]}"; do wait "$p" || rc=$?; done
  echo "smoke team stopped (exit code $rc)"
  exit $rc
}
trap stop INT TERM

echo "smoke team on domain $DOMAIN, profile $PROFILE: heartbeat_a (10 Hz), heartbeat_b (50 Hz), monitor"
"$BUILD/agents/heartbeat/coop_heartbeat" "${COMMON[@]}" --name heartbeat_a --rate 10 & pids+=($!)
"$BUILD/agents/heartbeat/coop_heartbeat" "${COMMON[@]}" --name heartbeat_b --rate 50 & pids+=($!)
"$BUILD/agents/monitor/coop_monitor" "${COMMON[@]}" --name monitor & pids+=($!)

if [ "$DURATION" != 0 ]; then
  sleep "$DURATION"
  stop
fi
wait -n "${pids[@]}" || true
echo "a process of the smoke team exited on its own; stopping the others"
stop
