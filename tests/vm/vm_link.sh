# vcan0 goes down and up, then away and back, under a running stream: the reader reports each
# loss, re-opens and carries on.
. /data/vm_lib.sh
can_probe link-watch --iface vcan0 --stop-file /tmp/stop --min-downs 2 --min-after 300 --timeout-s 100 \
  --ready /tmp/ready --sender-log /tmp/refused.txt >/tmp/watch.log 2>&1 &
watch=$!
wait_for /tmp/ready
can_probe send --iface vcan0 --pattern seq --count 3000 --gap-us 1000 --tolerate-down --refused-log /tmp/refused.txt >/tmp/send.log 2>&1 &
sender=$!
sleep 1
echo "link: vcan0 down"; ip link set vcan0 down
sleep 0.5
echo "link: vcan0 up"; ip link set vcan0 up
sleep 1
echo "link: vcan0 deleted"; ip link del vcan0
sleep 0.5
echo "link: vcan0 re-created"; ip link add dev vcan0 type vcan && ip link set vcan0 mtu 16 && ip link set vcan0 up
wait $sender || fail "sender exited $?"
touch /tmp/stop
wait $watch || fail "link-watch exited $?"
cat /tmp/send.log /tmp/watch.log
cp /tmp/send.log /tmp/watch.log /out/ 2>/dev/null
exit $rc
