#!/usr/bin/env bash
# Installs what is needed, builds the default preset and runs every test (VM tests included).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
cmake --preset default
cmake --build --preset default -j"$(nproc)"
ctest --preset default "$@"
