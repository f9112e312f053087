#!/usr/bin/env bash
# The aarch64 cross build (issue 9's stretch goal; not in CI: about 30 minutes on 2 cores).
#   1. installs Debian's crossbuild-essential-arm64, qemu-user and the arm64 -dev packages of the
#      libraries drivelined links (multiarch: dpkg --add-architecture arm64);
#   2. builds the arm64 preset (cmake/toolchain-aarch64.cmake: library, daemon, CLI and tests);
#   3. runs the in-process test folders under qemu-user (the CLI and daemon tests start the built
#      binaries themselves, which needs binfmt_misc; they are left out rather than half-run);
#   4. runs the ARM `driveline analyze` on a bundled recording under qemu-user and compares its
#      events and ROM with the host build's (tools/cross_compare.py), and `drivelined --version`.
#   tools/cross_arm64.sh [ctest args...]
set -euo pipefail
cd "$(dirname "$0")/.."
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"

arm_packages=(libspdlog-dev:arm64 libfmt-dev:arm64 libyaml-cpp0.7:arm64 libsystemd-dev:arm64
              libfftw3-dev:arm64 liblzma-dev:arm64 zlib1g-dev:arm64 libboost-dev:arm64)
host_packages=(crossbuild-essential-arm64 qemu-user)
missing=()
for p in "${host_packages[@]}" "${arm_packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "cross_arm64: installing ${missing[*]}"
  $SUDO dpkg --add-architecture arm64
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
bash tools/setup.sh  # the host's packages and the report's npm modules (the configure embeds uPlot)

cmake --preset arm64
cmake --build --preset arm64 -j"$(nproc)"
readelf -h build/arm64/bin/drivelined | grep -q 'Machine:.*AArch64' ||
  { echo "cross_arm64: build/arm64/bin/drivelined is not an aarch64 binary" >&2; exit 1; }
# Some of those tests start the built tool: the kernel must run an aarch64 ELF itself, by
# binfmt_misc and qemu-user (as Debian's qemu-user-binfmt sets up on a booted system; the arm64
# libc of the -dev packages above gives it its loader in /lib).
if [ ! -e /proc/sys/fs/binfmt_misc/qemu-aarch64 ]; then
  [ -e /proc/sys/fs/binfmt_misc/register ] || $SUDO mount -t binfmt_misc binfmt_misc /proc/sys/fs/binfmt_misc || true
  magic='\x7fELF\x02\x01\x01\x00\x00\x00\x00\x00\x00\x00\x00\x00\x02\x00\xb7\x00'
  mask='\xff\xff\xff\xff\xff\xff\xff\x00\xff\xff\xff\xff\xff\xff\xff\xff\xfe\xff\xff\xff'
  printf '%s' ":qemu-aarch64:M::$magic:$mask:/usr/bin/qemu-aarch64:" | $SUDO tee /proc/sys/fs/binfmt_misc/register > /dev/null ||
    echo "cross_arm64: no binfmt_misc here: the tests that start the tool will fail" >&2
fi
# -LE bitexact: the bundled recordings are byte for byte what an x86-64 build makes; aarch64 fuses
# multiply-adds, so its recordings differ in the last digits (its analysis is compared below).
ctest --preset arm64 -R '^(arch|can|rt|dsp|detect|estimate|pipeline|twin|explain|rom):' -LE bitexact "$@"

run_arm() { qemu-aarch64 -L /usr/aarch64-linux-gnu "$@"; }
run_arm build/arm64/bin/drivelined --version
# The host's tool from the same sources (does nothing when it is current).
[ -f build/default/build.ninja ] || cmake --preset default
cmake --build --preset default -j"$(nproc)" --target driveline_cli
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for rec in road_g4_73 rough_g4_73; do
  log="data/recordings/$rec.log.xz"
  build/default/bin/driveline analyze --config config/analyzer.yaml --log "$log" --json "$out/host.json" > /dev/null
  run_arm build/arm64/bin/driveline analyze --config config/analyzer.yaml --log "$log" --json "$out/arm.json" > /dev/null
  /usr/bin/python3 tools/cross_compare.py "$out/host.json" "$out/arm.json" "$rec"
done
echo "cross_arm64: done"
