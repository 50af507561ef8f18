#!/usr/bin/env bash
# Installs every build, test and runtime dependency of skyfix from Debian 12 packages.
#
# This is the only place dependencies are installed: CI, `make demo`, `make test` and
# `make install` all call it. It is idempotent: packages already present are skipped, and
# when nothing is missing it returns without touching apt. Run as root (or with sudo).
#
#   scripts/install-deps.sh           # install what is missing
#   scripts/install-deps.sh --check   # list what is missing, exit 1 if anything is
set -euo pipefail

PACKAGES=(
  # toolchain
  build-essential cmake ninja-build ccache pkg-config git
  # core
  libeigen3-dev libopencv-dev libgeographiclib-dev libtomlplusplus-dev libspdlog-dev libfmt-dev
  # CLI
  libcli11-dev
  # estimators
  libceres-dev
  # sensors: GeoTIFF, EXIF/XMP, tile database
  libgdal-dev gdal-bin libexiv2-dev libsqlite3-dev sqlite3
  # recordings: MCAP chunks (zlib's CRC32, zstd and lz4 compression); the Foxglove server's JSON parser
  zlib1g-dev libzstd-dev liblz4-dev nlohmann-json3-dev
  # links: HMAC-SHA256 signing of datagrams (libcrypto); ROS 2 pose topics over DDS (idlc)
  libssl-dev cyclonedds-dev cyclonedds-tools
  # tests and benchmarks (gpsd: the NMEA output's and gpsd_source's integration tests;
  # GStreamer's base plugins and tools: video_capture's test pipeline, videotestsrc)
  libgtest-dev libgmock-dev libbenchmark-dev gpsd gpsd-clients gstreamer1.0-plugins-base gstreamer1.0-tools
  # the MAVLink tests' stand-in autopilot runs node-mavlink (npm) on Node.js
  # (scripts/mavlink/install.sh; Debian's nodejs has no npm of its own: the npm package below)
  nodejs
  # fuzzing (make fuzz): clang with libFuzzer and its sanitizer runtimes
  clang libclang-rt-14-dev
  # plots and scripts
  python3 python3-numpy python3-matplotlib
)

source "$(dirname "$0")/lib/install-packages.sh"
# Debian's nodejs comes without npm (the npm package); NodeSource's nodejs has it inside.
if ! command -v npm >/dev/null && ! dpkg-query -W -f='${Version}' nodejs 2>/dev/null | grep -q nodesource; then
  PACKAGES+=(npm)
fi
if [[ ${1:-} == --check ]]; then
  install_packages install-deps --check "${PACKAGES[@]}"
else
  install_packages install-deps "${PACKAGES[@]}"
fi
