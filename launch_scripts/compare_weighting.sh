#!/bin/bash
# Beyond the paper: Scheme 2 with a fixed W = I against the adaptive W, with the full quadrotor
# and differential-drive dynamics, noisy sensors and wind (paper_gazebo), same seed, both in
# lockstep (deterministic), then `coopctl compare` (table + plot).
#   launch_scripts/compare_weighting.sh [OUT_DIR]      (default runs/weighting-comparison)
# Extra environment: COOP_BUILD_DIR (default build/), COOP_DOMAIN (default 42).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${COOP_BUILD_DIR:-$ROOT/build}
OUT=${1:-runs/weighting-comparison}
DOMAIN=${COOP_DOMAIN:-42}
COOPCTL="$BUILD/agents/coopctl/coopctl"
SCENARIOS="$ROOT/launch_scripts/scenarios"
mkdir -p "$OUT"
for run in adaptive:paper_gazebo fixed:paper_gazebo_fixed_w; do
  name=${run%%:*}
  scenario=${run#*:}
  echo "== $scenario (lockstep)"
  "$COOPCTL" launch "$SCENARIOS/$scenario.txtpb" --time-mode lockstep --domain "$DOMAIN" \
    --out "$OUT/$name" | tail -n 3
done
"$COOPCTL" compare "$OUT/fixed" "$OUT/adaptive" --labels "fixed W = I,adaptive W" \
  --out "$OUT/compare"
