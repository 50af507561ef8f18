#!/usr/bin/env bash
# Installs Slurm and munge from Debian's packages, for `make test-slurm` and for building maps
# on a cluster (docs/maps.md). Not part of scripts/install-deps.sh: most users never need it.
# Idempotent: returns at once when everything is present.
#
#   scripts/slurm/install-slurm.sh
set -euo pipefail
source "$(dirname "$0")/../lib/install-packages.sh"
install_packages install-slurm slurm-wlm munge
