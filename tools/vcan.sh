#!/usr/bin/env bash
# vcan.sh up|down [N]: create (and bring up) or delete the virtual CAN interface vcanN (default 0)
# for bench replays where systemd's vcan@N.service is not available (containers, the VM harness).
# Needs CAP_NET_ADMIN (root). `up` on an existing vcanN only brings it up; `down` on a missing one
# is not an error, so both can be run twice.
set -euo pipefail
usage() { echo "usage: $0 up|down [N]" >&2; exit 2; }
[ $# -ge 1 ] && [ $# -le 2 ] || usage
n=${2:-0}
[[ $n =~ ^[0-9]+$ ]] || { echo "vcan.sh: N must be a number, got '$n'" >&2; exit 2; }
dev=vcan$n
case $1 in
  up)
    if ! ip link show dev "$dev" >/dev/null 2>&1 && ! ip link add dev "$dev" type vcan; then
      echo "vcan.sh: cannot create $dev: needs root and the kernel's vcan module (modprobe vcan)" >&2
      exit 1
    fi
    ip link set up "$dev"
    echo "vcan.sh: $dev up (replay with: canplayer -I rec.log $dev=can0)"
    ;;
  down)
    if ip link show dev "$dev" >/dev/null 2>&1; then ip link delete dev "$dev"; fi
    echo "vcan.sh: $dev gone"
    ;;
  *) usage ;;
esac
