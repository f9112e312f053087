#!/usr/bin/env bash
# Installs every Debian 12 package drivelined needs to build, test, fuzz and run its VM tests.
# Idempotent: a second run installs nothing new. Needs root (or sudo).
set -euo pipefail

packages=(
  # toolchain and build
  build-essential cmake ninja-build pkg-config git clang libclang-rt-14-dev clang-format
  # libraries (see README "Dependencies")
  catch2 libspdlog-dev libfmt-dev libyaml-cpp-dev libcli11-dev nlohmann-json3-dev
  libboost-dev libeigen3-dev libsystemd-dev libfftw3-dev libbenchmark-dev liblzma-dev zlib1g-dev
  # independent numerical references and plotting
  python3 python3-numpy python3-scipy python3-mpmath python3-yaml python3-matplotlib
  # CAN interoperability and the SocketCAN VM harness
  xz-utils gzip can-utils qemu-system-x86 linux-image-amd64 busybox-static kmod cpio
  # packaging: systemd-analyze verify, dpkg-shlibdeps (cpack's Depends), the kill and ip the units run
  systemd dpkg-dev iproute2 procps
  # the run report's browser test (node and npm: below, only where there are none)
  chromium
)
# A machine with a node of its own (with its npm) keeps it: Debian's npm conflicts with such a node.
command -v npm >/dev/null 2>&1 || packages+=(nodejs npm)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
else
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  echo "setup: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q
  $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# The report's uPlot (inlined into the HTML at build time) and the browser test's playwright-core,
# exactly as tools/report/package-lock.json pins them; the configure needs them (npm registry).
report="$(dirname "$0")/report"
if ! (cd "$report" && npm ls --omit=optional >/dev/null 2>&1); then
  echo "setup: npm ci in tools/report"
  (cd "$report" && npm ci --no-audit --no-fund)
fi
