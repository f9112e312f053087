#!/bin/sh
# The bundled recordings and their truths (data/recordings) are what tools/twin/make_recordings.sh
# makes with this build: every accuracy test that reads a truth file trusts it, so a change to the
# twin, a scenario or the truth's rules that is not followed by a regeneration fails here, naming
# the file and the first line that differs.
# usage: bundled_recordings.sh path/to/driveline source-dir
set -eu
tool=$1
src=$2
command -v xz > /dev/null || { echo "FAIL: xz is not installed (Debian xz-utils)"; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
trap 'exit 1' INT TERM HUP  # dash runs the EXIT trap on exit, not when a signal kills it
DRIVELINE_NO_XZ=1 sh "$src/tools/twin/make_recordings.sh" "$tool" "$work" > "$work/make.out" 2>&1 || {
  cat "$work/make.out"
  echo "FAIL: make_recordings.sh failed"
  exit 1
}
bad=0
n=0
for truth in "$src"/data/recordings/*.truth.json; do
  [ -f "$truth" ] || continue  # the pattern itself: no truth files
  name=$(basename "$truth" .truth.json)
  n=$((n + 1))
  if ! cmp -s "$truth" "$work/$name.truth.json"; then
    echo "FAIL: data/recordings/$name.truth.json differs from what make_recordings.sh makes now:"
    diff "$truth" "$work/$name.truth.json" | head -n 12
    bad=1
  fi
  if ! xz -dc "$src/data/recordings/$name.log.xz" | cmp -s - "$work/$name.log"; then
    echo "FAIL: data/recordings/$name.log.xz differs from what make_recordings.sh makes now:"
    xz -dc "$src/data/recordings/$name.log.xz" | cmp - "$work/$name.log" || true
    bad=1
  fi
done
for made in "$work"/*.truth.json; do
  [ -f "$made" ] || continue
  name=$(basename "$made" .truth.json)
  if [ ! -f "$src/data/recordings/$name.truth.json" ]; then
    echo "FAIL: make_recordings.sh makes $name, which data/recordings does not hold"
    bad=1
  fi
done
if [ "$n" -eq 0 ]; then
  echo "FAIL: no truth files in $src/data/recordings"
  bad=1
fi
[ "$bad" -eq 0 ] && echo "ok: $n recordings and truths identical to a fresh make_recordings.sh"
exit "$bad"
