#!/usr/bin/env bash
# test_broken_units.sh ROOT: verify_units.sh must reject drivelined.service with one deliberate
# error, for each kind of error systemd only warns about and for one it fails on. ROOT is the
# tree test_install.sh staged. Fails if any mutant passes (or the unmutated unit fails).
set -euo pipefail
root=$1
here=$(dirname "$0")
unit=$root$DL_UNITDIR/drivelined.service
"$here/verify_units.sh" --max-exposure 20 "$root" "$DL_UNITDIR/drivelined.service" >/dev/null || { echo "the unmutated unit fails"; exit 1; }
mutants=(
  's/^WatchdogSec=/WatchdogSecs=/'                                   # misspelled key
  's/^Type=notify/Type=notfy/'                                       # bad value
  's/^RestrictAddressFamilies=AF_CAN/RestrictAddressFamilies=AF_CANN/'
  's/^SystemCallFilter=@system-service/SystemCallFilter=@system-servic/'
  "s|^ExecStart=$DL_BINDIR/drivelined|ExecStart=$DL_BINDIR/drivelined-missing|"  # binary absent
)
fail=0
for m in "${mutants[@]}"; do
  sed "$m" "$unit" > "${unit%.service}-mutant.service"
  cmp -s "$unit" "${unit%.service}-mutant.service" && { echo "mutation $m changed nothing"; fail=1; }
  if "$here/verify_units.sh" "$root" "$DL_UNITDIR/drivelined-mutant.service" >/dev/null; then
    echo "verify_units passed a broken unit: $m"; fail=1
  else
    echo "rejected: $m"
  fi
done
# Hardening dropped: verify has nothing to say, the exposure bound must catch it.
grep -v -E '^(Protect|Private|Restrict|CapabilityBoundingSet|SystemCall|NoNewPrivileges)' "$unit" >"${unit%.service}-mutant.service"
if "$here/verify_units.sh" --max-exposure 20 "$root" "$DL_UNITDIR/drivelined-mutant.service" >/dev/null; then
  echo "verify_units passed a unit without its hardening"; fail=1
else
  echo "rejected: hardening removed"
fi
rm -f "${unit%.service}-mutant.service"
exit $fail
