# vm_lib.sh — helpers for the in-VM test scripts (busybox sh). Sourced from /data/vm_lib.sh.
rc=0
fail() { echo "FAIL: $*"; rc=1; }
# wait_for FILE [TENTHS]: wait until FILE exists (default 10 s).
wait_for() {
  n=0
  while [ ! -e "$1" ]; do
    n=$((n + 1))
    [ "$n" -gt "${2:-100}" ] && { fail "timed out waiting for $1"; return 1; }
    sleep 0.1
  done
}
# run NAME CMD...: run a step, fail the test if it fails, keep its output in /out/NAME.log.
run() {
  name=$1; shift
  echo "== $name: $*"
  "$@" >/tmp/$name.log 2>&1
  status=$?
  cat /tmp/$name.log
  [ -d /out ] && cp /tmp/$name.log /out/$name.log
  [ "$status" -eq 0 ] || fail "$name exited $status"
}
