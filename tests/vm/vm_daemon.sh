# drivelined end to end on a real kernel CAN stack: canplayer replays a recording into vcan0 at
# recorded pace, drivelined reads vcan0 and publishes its ROM frames on vcan0, candump captures
# them into /out/rom.log. Mid-run vcan0 goes down for 2 s; drivelined must live through it. At
# the end SIGTERM must stop it with exit 0 within 2 s. The host side (vm_daemon_host.sh) decodes
# /out/rom.log and checks CRC, counters and the figures against the recording's truth.
. /data/vm_lib.sh
rec=$(ls /data/*.log | head -n 1)
down_at_s=$(cat /data/down_at_s)
echo "recording: $rec, $(wc -l < "$rec") frames; vcan0 down at ${down_at_s} s for 2 s"

drivelined --config /data/config/drivelined.yaml >/out/drivelined.log 2>&1 &
daemon=$!
# Only the ROM ids 0x6D0..0x6D7; -D: candump stays when vcan0 goes down.
candump -D -L vcan0,6D0:7F8 >/out/rom.log 2>/out/candump.err &
dump=$!
n=0
until grep -q "reading vcan0" /out/drivelined.log; do
  n=$((n + 1))
  [ "$n" -gt 200 ] && { fail "drivelined did not start"; cat /out/drivelined.log; exit 1; }
  sleep 0.1
done

# canplayer gives up on the first refused write, so the outage is made between two canplayer
# runs: the recording is cut at down_at_s, the 2 s behind it are what the outage loses.
start=$(awk 'NR == 1 { sub(/^\(/, "", $1); print $1 + 0; exit }' "$rec")
awk -v cut="$start" -v d="$down_at_s" '{ t = substr($1, 2) + 0; if (t < cut + d) print > "/tmp/a.log";
  else if (t >= cut + d + 2) print > "/tmp/b.log" }' "$rec"
echo "part A $(wc -l < /tmp/a.log) frames, part B $(wc -l < /tmp/b.log) frames"
canplayer -I /tmp/a.log vcan0=can0 || fail "canplayer (part A) exited $?"
echo "link: vcan0 down"; ip link set vcan0 down
sleep 2
echo "link: vcan0 up"; ip link set vcan0 up
cansend vcan0 6D7#  # marks the moment in candump's capture: the check attributes losses by it
canplayer -I /tmp/b.log vcan0=can0 || fail "canplayer (part B) exited $?"
sleep 1  # the last event's fit and publish

kill -0 "$daemon" 2>/dev/null || fail "drivelined died during the run"
kill -TERM "$daemon"
n=0
while kill -0 "$daemon" 2>/dev/null; do
  n=$((n + 1))
  [ "$n" -gt 20 ] && break
  sleep 0.1
done
if kill -0 "$daemon" 2>/dev/null; then
  fail "drivelined still running 2 s after SIGTERM"
  kill -KILL "$daemon"
fi
wait "$daemon"
status=$?
echo "drivelined exited $status after SIGTERM (within ${n} x 0.1 s)"
[ "$status" -eq 0 ] || fail "drivelined exited $status after SIGTERM"
kill -TERM "$dump"
wait "$dump"
cp /tmp/drivelined.state /out/ 2>/dev/null || fail "no state file written"
echo "captured $(wc -l < /out/rom.log) ROM frames"
exit $rc
