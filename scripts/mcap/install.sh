#!/usr/bin/env bash
# Installs the independent Foxglove peers (scripts/mcap/read.mjs, an MCAP reader; ws_client.mjs, a
# Foxglove WebSocket client) and their pinned npm packages
# (@mcap/core 2.2.2, @foxglove/wasm-zstd 1.0.1, @foxglove/wasm-lz4 1.0.2, @foxglove/ws-protocol 0.8.0,
# ws 8.18.0) into DEST, from the npm
# registry. Used by the recording tests; nothing is vendored.
#
#   scripts/mcap/install.sh DEST        # then: node DEST/read.mjs FILE.mcap
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
dest=${1:?usage: install.sh DEST}
command -v npm >/dev/null || { echo "mcap peer: npm is not installed (scripts/install-deps.sh installs nodejs)"; exit 1; }
mkdir -p "$dest"
cp "$here/package.json" "$here/package-lock.json" "$here/read.mjs" "$here/ws_client.mjs" "$dest/"
if [[ -f $dest/node_modules/.package-lock.json ]] && cmp -s "$here/package-lock.json" "$dest/.installed-lock.json"; then
  exit 0  # already installed from this lock file
fi
(cd "$dest" && npm ci --no-audit --no-fund --loglevel=error)
cp "$here/package-lock.json" "$dest/.installed-lock.json"
echo "mcap peer: @mcap/core $(cd "$dest" && node -p "require('./node_modules/@mcap/core/package.json').version") in $dest"
