# Our writer to our reader: every CAN FD length and flag, classic kinds, raw DLCs; error frames
# by error mask with their class decoded; kernel filters from ids of interest; kernel drops on a
# too-small receive queue counted exactly (SO_RXQ_OVFL).
. /data/vm_lib.sh
run roundtrip can_probe roundtrip --fd-iface vcanfd0 --iface vcan0
run errors can_probe errors --iface vcan0
run filter can_probe filter --iface vcan0
can_probe drops --iface vcan0 --id 0x321 --count 3000 --rcvbuf 4096 --ready /tmp/ready --sender-done /tmp/sent \
  >/tmp/drops.log 2>&1 &
probe=$!
wait_for /tmp/ready
cangen vcan0 -I 321 -L 8 -D i -g 0 -n 3000 || fail "cangen exited $?"
touch /tmp/sent
wait $probe || fail "drops exited $?"
cat /tmp/drops.log
exit $rc
