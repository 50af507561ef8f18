#!/usr/bin/env bash
# Installs the autopilot stand-in (scripts/mavlink/autopilot.mjs) and its pinned npm packages
# (node-mavlink 2.3.0, and the mavlink-mappings it requires) into DEST, from the npm registry.
# Used by the MAVLink tests (a ctest fixture) and by `make live-run-mavlink`; nothing is vendored.
#
#   scripts/mavlink/install.sh DEST        # then: node DEST/autopilot.mjs --help
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
dest=${1:?usage: install.sh DEST}
command -v npm >/dev/null || { echo "mavlink peer: npm is not installed (scripts/install-deps.sh installs nodejs)"; exit 1; }
mkdir -p "$dest"
cp "$here/package.json" "$here/package-lock.json" "$here/autopilot.mjs" "$here/parse_bench.mjs" "$dest/"
if [[ -f $dest/node_modules/.package-lock.json ]] && cmp -s "$here/package-lock.json" "$dest/.installed-lock.json"; then
  exit 0  # already installed from this lock file
fi
(cd "$dest" && npm ci --no-audit --no-fund --loglevel=error)
cp "$here/package-lock.json" "$dest/.installed-lock.json"
echo "mavlink peer: node-mavlink $(cd "$dest" && node -p "require('./node_modules/node-mavlink/package.json').version") in $dest"
