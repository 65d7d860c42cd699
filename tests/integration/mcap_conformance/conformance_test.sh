#!/bin/sh
# conformance_test.sh BUILD_DIR GENERATOR DUMP: recordings written by coop_mcap (complete, killed
# mid-chunk, cut short) are read by the official TypeScript reader @mcap/core and must agree
# with coop_mcap's own reader. Exit 77 (skip) without node/npm.
set -u
here=$(cd "$(dirname "$0")" && pwd)
modules=$("$here/npm_install.sh" "$1")
rc=$?
[ $rc -eq 0 ] || exit $rc
work=$(mktemp -d /tmp/coop-mcap-conf-XXXXXX)
trap 'rm -rf "$work"' EXIT
"$2" "$work" || exit 1
status=0
for f in complete killed cut; do
  "$3" --json "$work/$f.mcap" >"$work/$f.json" || { echo "FAIL: coop_mcap_dump $f.mcap"; status=1; }
done
node "$here/check.mjs" "$modules" complete "$work/complete.mcap" "$work/complete.json" || status=1
# The killed file's closed chunks hold most of its 450 messages; the open one only ours recover.
node "$here/check.mjs" "$modules" unfinished "$work/killed.mcap" "$work/killed.json" --min 300 \
  || status=1
node "$here/check.mjs" "$modules" unfinished "$work/cut.mcap" "$work/cut.json" --min 100 \
  || status=1
exit $status
