#!/bin/sh
# npm_install.sh BUILD_DIR: makes sure BUILD_DIR/mcap_conformance/node_modules holds the pinned
# @mcap/core, @foxglove/omgidl-parser and @foxglove/omgidl-serialization (package.json +
# package-lock.json beside this script, installed with `npm ci`; reinstalled when the lock changes).
# Prints the modules directory. Exit 77 (skip) when node or npm is missing or the install fails.
set -u
here=$(cd "$(dirname "$0")" && pwd)
dest="$1/mcap_conformance"
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  echo "SKIP: node and npm are needed for the MCAP conformance check (apt-get install nodejs npm)" >&2
  exit 77
fi
pinned=$(sed -n 's/.*"@mcap\/core": *"\([^"]*\)".*/\1/p' "$here/package.json")
installed=$(sed -n 's/^ *"version": *"\([^"]*\)".*/\1/p' \
  "$dest/node_modules/@mcap/core/package.json" 2>/dev/null | head -n 1)
if [ "$installed" != "$pinned" ] || ! cmp -s "$here/package-lock.json" "$dest/package-lock.json"; then
  mkdir -p "$dest"
  cp "$here/package.json" "$here/package-lock.json" "$dest/"
  echo "installing @mcap/core@$pinned into $dest" >&2
  if ! (cd "$dest" && npm ci --no-audit --no-fund --loglevel=error >&2); then
    echo "SKIP: npm ci of @mcap/core@$pinned failed (npm registry unreachable?)" >&2
    exit 77
  fi
fi
echo "$dest"
