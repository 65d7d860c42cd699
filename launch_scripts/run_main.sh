#!/bin/bash
# The main job: set up (packages + build), then run the paper's simulation 2 with the whole team
# (simulator, UAV, 4 UGVs, localizer, controller, weighting gain, mission, recorder), in lockstep,
# and write the report (plots + summary.json). Ctrl-C stops the team early; the report is still
# written from what was recorded. Extra arguments go to `coopctl launch`, e.g.
#   launch_scripts/run_main.sh --time-mode realtime
#   COOP_SCENARIO=launch_scripts/scenarios/paper_gazebo.txtpb launch_scripts/run_main.sh
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${COOP_BUILD_DIR:-$ROOT/build}
"$ROOT/launch_scripts/setup.sh"
SCENARIO=${COOP_SCENARIO:-$ROOT/launch_scripts/scenarios/paper_sim2.txtpb}
exec "$BUILD/agents/coopctl/coopctl" launch "$SCENARIO" "$@"
