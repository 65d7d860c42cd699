#!/bin/bash
# The main job: set up (packages + build), then run the smoke team until Ctrl-C.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$ROOT/launch_scripts/setup.sh"
exec "$ROOT/launch_scripts/smoke_team.sh" "$@"
