# can-utils canplayer replays a bundled twin recording (issue 3) in real time onto vcan0, and our
# SocketCAN reader receives every frame of it, in order, bit for bit, with no kernel drop.
# The recording is candump -l of interface can0, so canplayer maps it: vcan0=can0.
. /data/vm_lib.sh
xzcat /data/road_g3_56.log.xz > /tmp/rec.log || fail "cannot unpack the recording"
echo "recording: $(wc -l < /tmp/rec.log) lines"
can_probe recv-log --log /tmp/rec.log --ready /tmp/ready --timeout-s 120 >/tmp/recv-log.log 2>&1 &
probe=$!
wait_for /tmp/ready
canplayer -I /tmp/rec.log vcan0=can0 || fail "canplayer exited $?"
wait $probe || fail "recv-log exited $?"
cat /tmp/recv-log.log
cp /tmp/recv-log.log /out/ 2>/dev/null
exit $rc
