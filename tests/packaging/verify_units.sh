#!/usr/bin/env bash
# verify_units.sh [--max-exposure N] ROOT UNIT...: `systemd-analyze verify --root=ROOT` on
# ROOT/UNIT (UNIT a path inside ROOT, such as /lib/systemd/system/x.service); with
# --max-exposure also `systemd-analyze security` at most N (0-100; `security` prints N/10), so a
# dropped hardening line fails too.
# Passes only on exit 0 *and* no output: systemd 252 exits 0 on an unknown key or a value it
# cannot parse ("ignoring"), which would otherwise let a typo in a hardening line through.
# ROOT is a scratch install of drivelined alone; what the target system brings is copied in
# first where missing: systemd's own units (sysinit.target, ...), /bin/kill (procps, Depends)
# and /sbin/ip (iproute2, Recommends), because verify checks every Exec*= binary under ROOT.
set -euo pipefail
max_exposure=
if [ "${1:-}" = --max-exposure ]; then max_exposure=$2; shift 2; fi
root=$1; shift
unitdir=/lib/systemd/system
command -v systemd-analyze >/dev/null || { echo "verify_units: systemd-analyze not installed (package systemd)"; exit 1; }
[ -e "$unitdir/sysinit.target" ] || { echo "verify_units: no $unitdir/sysinit.target on this host to stand in"; exit 1; }
mkdir -p "$root$unitdir" "$root/bin" "$root/sbin"
cp -rn "$unitdir/." "$root$unitdir/"
[ -e "$root/bin/kill" ] || cp /bin/kill "$root/bin/kill"
[ -e "$root/sbin/ip" ] || cp /sbin/ip "$root/sbin/ip"
status=0
for path in "$@"; do
  unit=$(basename "$path")
  [ -f "$root$path" ] || { echo "verify_units: $root$path missing"; status=1; continue; }
  # A template is verified as an instance, the way it runs.
  name=$path
  case $unit in *@.service) name=${path%@.service}@0.service; ln -sfn "$unit" "$root$name" ;; esac
  if out=$(cd / && systemd-analyze verify --root="$root" "$name" 2>&1) && [ -z "$out" ]; then
    echo "verify_units: $unit ok"
  else
    echo "verify_units: $unit FAILED"; echo "$out"; status=1
  fi
  if [ -n "$max_exposure" ]; then
    if out=$(cd / && systemd-analyze security --offline=true --threshold="$max_exposure" --root="$root" "$name" 2>&1); then
      echo "verify_units: $unit $(grep -o 'exposure level.*' <<<"$out")"
    else
      echo "verify_units: $unit exposure above $max_exposure:"; grep -E '✗|Overall' <<<"$out"; status=1
    fi
  fi
done
exit $status
