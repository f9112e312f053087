#!/usr/bin/env bash
# run-in-vm.sh — run a command inside a throw-away Debian kernel with a real SocketCAN stack.
#
# Why: the build machine's kernel has no AF_CAN, so anything that needs can/can-raw/vcan boots
# Debian's own kernel (linux-image-amd64) under qemu-system-x86_64 with software emulation
# (-accel tcg, no KVM needed) and a small initramfs assembled here: busybox-static, the kernel's
# can, can-raw, can-dev and vcan modules (order from `modprobe --show-depends`), the can-utils
# binaries, and whatever binaries and files the caller names, each binary with every shared
# library `ldd` lists plus the dynamic loader at the same paths. /init brings up
#   vcan0    classic CAN (mtu 16; vcan's own default would be FD)
#   vcanfd0  CAN FD (mtu 72)
# runs the command with /bin/sh, prints a marker line with its exit status on ttyS0 and powers
# off. qemu exits 0 on poweroff whatever happened inside, so the host reads the marker back from
# the console log; this script exits with the in-VM status.
#
# Usage: run-in-vm.sh [options] [--] COMMAND [ARG...]
#   --bin PATH         put the executable PATH (and its libraries) in the VM at /usr/local/bin
#   --file SRC[:DEST]  copy a plain file into the VM (DEST defaults to /data/<basename>)
#   --script FILE      run FILE with /bin/sh inside the VM (instead of COMMAND)
#   --out DIR          share host DIR read-write at /out inside the VM (virtio 9p)
#   --workdir DIR      where to build the initramfs and keep console.log (default: a mktemp
#                      directory, removed after a run that exited 0)
#   --timeout S        kill qemu after S seconds (default 240)
#   --mem MB           guest memory (default 512)
#   --smp N            guest CPUs (default 2)
#   --kernel PATH      kernel image (default: newest /boot/vmlinuz-*; or $DL_VM_KERNEL)
#   --quiet            do not echo the guest console at the end (it stays in WORKDIR)
# Exit status: the command's own status inside the VM, or 125 when the harness itself failed
# (qemu or kernel missing, no result marker, timeout) — always with a message saying why.
set -euo pipefail

die() { echo "run-in-vm: $*" >&2; exit 125; }
export PATH="$PATH:/usr/sbin:/sbin"  # modprobe lives there; ordinary users may not have it in PATH

bins=() files=() script="" out_dir="" workdir="" timeout_s=240 mem_mb=512 smp=2 quiet=0
kernel="${DL_VM_KERNEL:-}"
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) bins+=("$2"); shift 2 ;;
    --file) files+=("$2"); shift 2 ;;
    --script) script="$2"; shift 2 ;;
    --out) out_dir="$2"; shift 2 ;;
    --workdir) workdir="$2"; shift 2 ;;
    --timeout) timeout_s="$2"; shift 2 ;;
    --mem) mem_mb="$2"; shift 2 ;;
    --smp) smp="$2"; shift 2 ;;
    --kernel) kernel="$2"; shift 2 ;;
    --quiet) quiet=1; shift ;;
    --) shift; break ;;
    -*) die "unknown option $1 (see the header of $0)" ;;
    *) break ;;
  esac
done
[ -n "$script" ] || [ $# -gt 0 ] || die "nothing to run: give --script FILE or a command"

# --- what the host must have; a missing piece is a failure, never a silent pass ---------------
qemu=$(command -v qemu-system-x86_64 || true)
[ -n "$qemu" ] || die "qemu-system-x86_64 not found (Debian package qemu-system-x86; run tools/setup.sh)"
if [ -z "$kernel" ]; then
  kernel=$(ls -1 /boot/vmlinuz-* 2>/dev/null | sort -V | tail -n 1 || true)
fi
[ -n "$kernel" ] && [ -r "$kernel" ] || die "no readable kernel image (looked for ${kernel:-/boot/vmlinuz-*}; Debian package linux-image-amd64)"
kver=${kernel##*/vmlinuz-}
moddir=/lib/modules/$kver
[ -d "$moddir" ] || die "kernel modules for $kver not found in $moddir (linux-image-$kver)"
busybox=$(command -v busybox || true)
[ -n "$busybox" ] || die "busybox not found (Debian package busybox-static)"
file -L "$busybox" 2>/dev/null | grep -q 'statically linked' || ldd "$busybox" 2>&1 | grep -q 'not a dynamic' \
  || die "$busybox is not statically linked (install busybox-static)"
command -v modprobe >/dev/null || die "modprobe not found (Debian package kmod)"
command -v cpio >/dev/null || die "cpio not found (Debian package cpio)"
command -v cangen >/dev/null || die "can-utils not found (Debian package can-utils)"
[ -z "$script" ] || [ -r "$script" ] || die "script $script not readable"

own_workdir=0
if [ -z "$workdir" ]; then
  workdir=$(mktemp -d "${TMPDIR:-/tmp}/dl-vm.XXXXXX")
  own_workdir=1
fi
rm -rf "$workdir/root"
mkdir -p "$workdir/root"
root=$workdir/root
console=$workdir/console.log
: >"$console"

# --- initramfs contents ----------------------------------------------------------------------
mkdir -p "$root"/{bin,sbin,usr/bin,usr/sbin,usr/local/bin,proc,sys,dev,tmp,data,out,etc,modules}
cp "$busybox" "$root/bin/busybox"

# copy_with_libs SRC DEST: the executable plus every library ldd names and the loader, each at
# the same absolute path it has on the host (so the loader's search path finds them).
copy_with_libs() {
  local src=$1 dest=$2 lib
  cp -L "$src" "$root$dest"
  chmod +x "$root$dest"
  if ldd "$src" >/dev/null 2>&1; then
    for lib in $(ldd "$src" | grep -oE '(/[^ ]+)' | sort -u); do
      [ -e "$lib" ] || continue
      mkdir -p "$root$(dirname "$lib")"
      [ -e "$root$lib" ] || cp -L "$lib" "$root$lib"
    done
  fi
}

can_utils=(cangen candump canplayer cansend cansequence canbusload log2asc)
for tool in "${can_utils[@]}"; do
  p=$(command -v "$tool" || true)
  [ -n "$p" ] && copy_with_libs "$p" "/usr/bin/$tool"
done
for b in "${bins[@]}"; do
  [ -x "$b" ] || die "--bin $b is not an executable file"
  copy_with_libs "$b" "/usr/local/bin/$(basename "$b")"
done
for f in "${files[@]}"; do
  src=${f%%:*}; dest=/data/$(basename "$src")
  [ "$src" != "$f" ] && dest=${f#*:}
  [ -r "$src" ] || die "--file $src not readable"
  mkdir -p "$root$(dirname "$dest")"
  cp -L "$src" "$root$dest"
done
[ -z "$script" ] || cp "$script" "$root/test.sh"

# Kernel modules in load order. busybox insmod wants plain .ko files; decompress if packaged.
wanted=(can can-raw can-dev vcan)
[ -z "$out_dir" ] || wanted+=(virtio_pci 9pnet_virtio 9p)
: >"$root/modules/order"
for m in "${wanted[@]}"; do
  deps=$(modprobe -S "$kver" --show-depends "$m" 2>&1) || die "modprobe --show-depends $m for $kver: $deps"
  while read -r verb path _; do
    [ "$verb" = insmod ] || continue
    name=$(basename "$path"); name=${name%.xz}; name=${name%.zst}; name=${name%.gz}
    grep -qx "$name" "$root/modules/order" && continue
    case "$path" in
      *.ko.xz) xz -dc "$path" >"$root/modules/$name" ;;
      *.ko.zst) zstd -qdc "$path" >"$root/modules/$name" ;;
      *.ko.gz) gzip -dc "$path" >"$root/modules/$name" ;;
      *) cp "$path" "$root/modules/$name" ;;
    esac
    echo "$name" >>"$root/modules/order"
  done <<<"$deps"
done

nonce=$(od -An -N8 -tx8 /dev/urandom | tr -d ' ')
marker="DL-VM-RESULT-$nonce"
user_cmd=""
if [ -z "$script" ]; then
  user_cmd=$(printf '%q ' "$@")
  # printf %q is bash syntax; keep it simple for busybox sh by writing the command as a script.
  printf '%s\n' "$user_cmd" >"$root/test.sh"
fi

cat >"$root/init" <<EOF
#!/bin/busybox sh
/bin/busybox --install -s /bin
export PATH=/usr/local/bin:/usr/bin:/usr/sbin:/bin:/sbin
mount -t proc proc /proc
mount -t sysfs sysfs /sys
mount -t devtmpfs devtmpfs /dev
mount -t tmpfs tmpfs /tmp
fail() { echo "vm-init: \$*"; echo "$marker rc=125"; sync; poweroff -f; }
for m in \$(cat /modules/order); do insmod /modules/\$m || fail "insmod \$m failed"; done
ip link set lo up
ip link add dev vcan0 type vcan || fail "cannot create vcan0"
ip link set vcan0 mtu 16 || fail "cannot set vcan0 mtu 16"  # vcan defaults to FD (72)
ip link set vcan0 up || fail "cannot bring vcan0 up"
ip link add dev vcanfd0 type vcan || fail "cannot create vcanfd0"
ip link set vcanfd0 mtu 72 || fail "cannot set vcanfd0 mtu 72"
ip link set vcanfd0 up || fail "cannot bring vcanfd0 up"
if grep -q dlout /proc/cmdline; then
  mount -t 9p -o trans=virtio,version=9p2000.L dlout /out || fail "cannot mount the 9p share at /out"
fi
echo "vm-init: kernel \$(uname -r), running test"
cd /data
/bin/sh /test.sh
rc=\$?
sync
[ -d /out ] && umount /out 2>/dev/null
echo "$marker rc=\$rc"
poweroff -f
EOF
chmod +x "$root/init"

(cd "$root" && find . -print0 | cpio --null -o -H newc --quiet) >"$workdir/initramfs.cpio" \
  || die "cpio failed"

# --- boot ------------------------------------------------------------------------------------
qemu_args=(-accel tcg -m "$mem_mb" -smp "$smp" -nodefaults -no-user-config -display none
  -no-reboot -kernel "$kernel" -initrd "$workdir/initramfs.cpio"
  -serial "file:$console" -monitor none)
append="console=ttyS0 panic=-1 quiet loglevel=3 rdinit=/init"
if [ -n "$out_dir" ]; then
  mkdir -p "$out_dir"
  qemu_args+=(-virtfs "local,path=$out_dir,mount_tag=dlout,security_model=none,id=dlout")
  append="$append dlout"
fi
qemu_args+=(-append "$append")

start_ns=$(date +%s%N)
set +e
timeout --kill-after=5 "$timeout_s" "$qemu" "${qemu_args[@]}" </dev/null >"$workdir/qemu.log" 2>&1
qemu_rc=$?
set -e
elapsed_ms=$(( ($(date +%s%N) - start_ns) / 1000000 ))
elapsed_s=$(printf "%d.%03d" $((elapsed_ms / 1000)) $((elapsed_ms % 1000)))

[ "$quiet" = 1 ] || sed 's/^/  vm| /' "$console"
rc_line=$(grep -a "^$marker rc=" "$console" | tail -n 1 || true)
if [ -z "$rc_line" ]; then
  [ "$qemu_rc" = 124 ] && die "timeout after ${timeout_s}s without a result (console: $console)"
  cat "$workdir/qemu.log" >&2
  die "no result marker on the console (qemu exit $qemu_rc; console: $console)"
fi
rc=${rc_line##*rc=}; rc=${rc%%[^0-9]*}
if [ "$own_workdir" = 1 ] && [ "$rc" = 0 ]; then
  rm -rf "$workdir"  # ours, and nothing to look at; kept (with console.log) when something failed
  echo "run-in-vm: in-VM exit status $rc, cycle ${elapsed_s}s (kernel $kver)"
else
  echo "run-in-vm: in-VM exit status $rc, cycle ${elapsed_s}s (kernel $kver, workdir $workdir)"
fi
exit "$rc"
