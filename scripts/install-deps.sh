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
  # links: HMAC-SHA256 signing of datagrams (libcrypto); ROS 2 pose topics over DDS (idlc)
  libssl-dev cyclonedds-dev cyclonedds-tools
  # tests and benchmarks (gpsd: the NMEA output's and gpsd_source's integration tests;
  # GStreamer's base plugins and tools: video_capture's test pipeline, videotestsrc)
  libgtest-dev libgmock-dev libbenchmark-dev gpsd gpsd-clients gstreamer1.0-plugins-base gstreamer1.0-tools
  # fuzzing (make fuzz): clang with libFuzzer and its sanitizer runtimes
  clang libclang-rt-14-dev
  # plots and scripts
  python3 python3-numpy python3-matplotlib
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [[ ${1:-} == --check ]]; then
  if ((${#missing[@]})); then printf 'missing: %s\n' "${missing[*]}"; exit 1; fi
  echo "all dependencies installed"; exit 0
fi

if ((${#missing[@]} == 0)); then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

SUDO=""
if [[ $(id -u) -ne 0 ]]; then
  if command -v sudo >/dev/null; then SUDO=sudo; else
    echo "install-deps: need root to install: ${missing[*]}" >&2; exit 1
  fi
fi

echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
# Retry once on a stale package list (a fresh machine has none).
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install-deps: done"
