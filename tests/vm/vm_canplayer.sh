# A log written by dl::can::CandumpWriter is accepted by can-utils canplayer and arrives intact.
. /data/vm_lib.sh
run write-log can_probe write-log --log /tmp/ours.log --count 1200
head -n 4 /tmp/ours.log
cp /tmp/ours.log /out/ 2>/dev/null
can_probe recv-log --log /tmp/ours.log --ready /tmp/ready --timeout-s 60 >/tmp/recv-log.log 2>&1 &
probe=$!
wait_for /tmp/ready
canplayer -I /tmp/ours.log -t -g 1 || fail "canplayer exited $?"
wait $probe || fail "recv-log exited $?"
cat /tmp/recv-log.log
cp /tmp/recv-log.log /out/ 2>/dev/null
exit $rc
