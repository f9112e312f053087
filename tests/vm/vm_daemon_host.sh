#!/bin/bash
# vm_daemon_host.sh — the host half of `vm: daemon` (see README.md): unpacks the recording,
# boots the VM with drivelined and vm_daemon.sh, then checks what came out: the daemon's log
# (link loss and recovery seen), the captured ROM frames decoded by `driveline rom decode`
# (CRC, counters) and their figures against the recording's truth (vm_daemon_check.py).
#
# vm_daemon_host.sh SOURCE_DIR WORKDIR DRIVELINED DRIVELINE RECORDING DOWN_AT_S REQUIRED
#   RECORDING  a name under data/recordings (road_g4_73), DOWN_AT_S  when vcan0 goes down
#   (recording time), REQUIRED  figures that must be published (ti,to,lash)
set -u
src=$1 work=$2 drivelined=$3 driveline=$4 rec=$5 down_at_s=$6 required=$7
fail() { echo "FAIL: $*"; rc=1; }
rc=0
rm -rf "$work" && mkdir -p "$work/out" || exit 125
xz -dc "$src/data/recordings/$rec.log.xz" >"$work/$rec.log" || { echo "cannot unpack $rec"; exit 125; }
echo "$down_at_s" >"$work/down_at_s"
# The bundled analyzer file, with one change: TCG on a shared host delivers canplayer's frames
# in bursts (measured: 2 ms frames 9 ms apart at p99, 17 ms at p99.9; 10 ms frames up to 55 ms),
# which the default staleness limit (3 cycles) turns into paused estimators and lost events.
# A real bus has no such holes; the emulator does.
sed '/^grid:/a\  stale_cycles: 20  # vm: daemon only: TCG bursts (vm_daemon_host.sh)' \
  "$src/config/analyzer.yaml" >"$work/analyzer.yaml" || exit 125
grep -q "stale_cycles: 20" "$work/analyzer.yaml" || { echo "no grid: section in config/analyzer.yaml"; exit 125; }

SECONDS=0
"$src/tests/vm/run-in-vm.sh" --bin "$drivelined" --script "$src/tests/vm/vm_daemon.sh" \
  --file "$src/tests/vm/vm_lib.sh" \
  --file "$src/tests/vm/vm_daemon.yaml:/data/config/drivelined.yaml" \
  --file "$work/analyzer.yaml:/data/config/analyzer.yaml" \
  --file "$src/dbc/vehicle.dbc:/data/dbc/vehicle.dbc" \
  --file "$src/dbc/drivelined_rom.dbc:/data/dbc/drivelined_rom.dbc" \
  --file "$work/$rec.log" --file "$work/down_at_s" \
  --workdir "$work/vm" --out "$work/out" --timeout 180
vm_rc=$?
echo "VM part: exit $vm_rc after ${SECONDS} s"
[ "$vm_rc" -eq 125 ] && exit 125
[ "$vm_rc" -eq 0 ] || fail "in-VM part exited $vm_rc"

log=$work/out/drivelined.log
echo "== drivelined log (health, link, publish, stop lines)"
grep -E "health|publish|reading|stopped|error|critical|warn" "$log"
# The daemon logs the link's loss and return as they happen.
grep -q "input vcan0: link down" "$log" || fail "no log line saw vcan0 go down"
grep -q "input vcan0: link back up" "$log" || fail "no log line saw vcan0 come back"
grep -qE "critical|error" "$log" && fail "the daemon logged an error"

echo "== driveline rom decode"
"$driveline" rom decode --dbc "$src/dbc/drivelined_rom.dbc" --log "$work/out/rom.log" --json "$work/out/rom.json" \
  || fail "rom decode exited $?"
[ -s "$work/out/rom.json" ] || { fail "no rom.json"; exit 1; }
/usr/bin/python3 "$src/tests/vm/vm_daemon_check.py" "$work/out/rom.log" "$work/out/rom.json" "$src/data/recordings/$rec.truth.json" \
  "$log" "$required" || fail "the received ROM does not match the truth"
exit $rc
