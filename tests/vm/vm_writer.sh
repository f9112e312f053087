# Frames our writer sends are seen by can-utils candump, classic and FD, exactly as sent.
. /data/vm_lib.sh
for kind in classic:vcan0:3000 fd:vcanfd0:1024; do
  pattern=${kind%%:*}; rest=${kind#*:}; iface=${rest%%:*}; count=${rest#*:}
  candump -L -n "$count" -T 20000 -r 8388608 "$iface" >/tmp/candump-$pattern.log &
  dump=$!
  sleep 0.5  # candump has no ready signal; give it time to bind
  run send-$pattern can_probe send --iface "$iface" --pattern "$pattern" --count "$count" --gap-us 50
  wait $dump || fail "candump on $iface exited $?"
  echo "candump-$pattern: $(wc -l </tmp/candump-$pattern.log) lines"; head -n 3 /tmp/candump-$pattern.log
  cp /tmp/candump-$pattern.log /out/ 2>/dev/null
  run check-$pattern can_probe check-log --log /tmp/candump-$pattern.log --pattern "$pattern" --count "$count" --iface "$iface"
done
exit $rc
