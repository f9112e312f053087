# 100 000 frames from can-utils cangen through our reader thread and ring: zero loss, in order,
# monotonic kernel timestamps.
. /data/vm_lib.sh
can_probe recv-seq --iface vcan0 --id 0x123 --count 100000 --timeout-s 90 --ready /tmp/ready >/tmp/recv.log 2>&1 &
probe=$!
wait_for /tmp/ready
start=$(date +%s)
# Another id at the same time: the kernel filter must keep it out of the reader.
cangen vcan0 -I 456 -L 2 -D i -g 1 -n 500 &
noise=$!
cangen vcan0 -I 123 -L 8 -D i -g 0 -n 100000 || fail "cangen exited $?"
echo "cangen: 100000 frames sent in $(( $(date +%s) - start )) s (wall clock, whole seconds)"
wait $noise
wait $probe || fail "recv-seq exited $?"
cat /tmp/recv.log
cp /tmp/recv.log /out/ 2>/dev/null
exit $rc
