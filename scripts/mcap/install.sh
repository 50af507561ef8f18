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
source "$here/../lib/install-npm-peer.sh"
install_npm_peer "mcap peer" "$here" "$dest" @mcap/core read.mjs ws_client.mjs
