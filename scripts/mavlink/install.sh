#!/usr/bin/env bash
# Installs the autopilot stand-in (scripts/mavlink/autopilot.mjs) and its pinned npm packages
# (node-mavlink 2.3.0, and the mavlink-mappings it requires) into DEST, from the npm registry.
# Used by the MAVLink tests (a ctest fixture) and by `make live-run-mavlink`; nothing is vendored.
#
#   scripts/mavlink/install.sh DEST        # then: node DEST/autopilot.mjs --help
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
dest=${1:?usage: install.sh DEST}
source "$here/../lib/install-npm-peer.sh"
install_npm_peer "mavlink peer" "$here" "$dest" node-mavlink autopilot.mjs parse_bench.mjs
