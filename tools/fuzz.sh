#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan) and runs each for SECONDS (default 60),
# seeded from tests/fuzz/seeds/<name>/ and, for the DBC parser, the shared DBC corpus.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
cmake --preset fuzz
# Only the fuzz targets and what they link (not the explainer, which no input path reaches).
targets=()
for src in tests/fuzz/fuzz_*.cpp; do targets+=("$(basename "${src%.cpp}")"); done
cmake --build --preset fuzz -j"$(nproc)" --target "${targets[@]}"
shared=${DRIVELINE_SHARED_DIR:-$(cd .. && pwd)/shared}
status=0
for target in build/fuzz/fuzz/fuzz_*; do
  name=$(basename "$target")
  work=build/fuzz/corpus/${name#fuzz_}
  mkdir -p "$work"
  seeds=(tests/fuzz/seeds/${name#fuzz_})
  if [ "$name" = fuzz_dbc ] && [ -d "$shared/dbc-corpus" ]; then
    seeds+=("$shared/dbc-corpus/cantools" "$shared/dbc-corpus/opendbc")
  fi
  existing=()
  for s in "${seeds[@]}"; do [ -d "$s" ] && existing+=("$s"); done
  echo "fuzz: $name for ${seconds}s (seeds: ${existing[*]:-none})"
  # -timeout: an input that takes over 10 s is a finding (a hang), not a wait.
  # halt_on_error: the fuzz preset compiles UBSan recoverable, so a report would otherwise scroll by.
  if ! UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 "$target" -max_total_time="$seconds" -timeout=10 -max_len=1048576 -rss_limit_mb=4096 -print_final_stats=1 \
      -artifact_prefix="build/fuzz/$name-" "$work" "${existing[@]}" > "build/fuzz/$name.log" 2>&1; then
    echo "fuzz: $name FAILED; last lines of build/fuzz/$name.log:"
    tail -40 "build/fuzz/$name.log"
    status=1
  else
    grep -E 'stat::number_of_executed_units|Done [0-9]+ runs' "build/fuzz/$name.log" | tail -2
  fi
done
exit $status
