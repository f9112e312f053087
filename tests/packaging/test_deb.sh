#!/usr/bin/env bash
# test_deb.sh BUILD_DIR WORK VERSION: `cpack -G DEB` in BUILD_DIR, then the package's control
# data, then a real `dpkg -i` into a scratch root under WORK (its own dpkg database; maintainer
# scripts run chrootless with DPKG_ROOT set, so no chroot and no root needed), the installed
# drivelined's --version, verify_units.sh on the installed units, and remove / purge.
set -euo pipefail
# A command that fails under set -e says where, instead of ending the test silently.
trap 'echo "test_deb: line $LINENO: \"$BASH_COMMAND\" failed" >&2' ERR
build=$1 work=$2 version=$3
here=$(cd "$(dirname "$0")" && pwd)
start=$(date +%s)
fail=0
bad() { echo "test_deb: $*"; fail=1; }

rm -rf "$work"; mkdir -p "$work/out"
(cd "$build" && cpack -G DEB -B "$work/out" >"$work/cpack.log" 2>&1) || { cat "$work/cpack.log"; exit 1; }
deb=$work/out/drivelined_${version}_$(dpkg --print-architecture).deb
[ -f "$deb" ] || { ls "$work/out"; echo "test_deb: $deb not made"; exit 1; }
echo "test_deb: built $(basename "$deb") ($(du -k "$deb" | cut -f1) KiB) in $(( $(date +%s) - start )) s"

field() { dpkg-deb -f "$deb" "$1"; }
[ "$(field Package)" = drivelined ] || bad "Package: $(field Package)"
[ "$(field Version)" = "$version" ] || bad "Version: $(field Version)"
[ -n "$(field Maintainer)" ] || bad "no Maintainer"
[ -n "$(field Section)" ] || bad "no Section"
[ -n "$(field Description)" ] || bad "no Description"
case ", $(field Suggests), " in *", can-utils"[,\ ]*) ;; *) bad "Suggests: $(field Suggests) lacks can-utils" ;; esac
depends=$(field Depends)
echo "test_deb: Depends: $depends"
# dpkg-shlibdeps' result against an independent account: the package owning every library the
# binaries are linked against (ELF NEEDED) must be in Depends.
for bin in "$build/bin/drivelined" "$build/bin/driveline"; do
  for lib in $(objdump -p "$bin" | awk '/NEEDED/ {print $2}'); do
    # awk reads to the end (no early exit): under pipefail a SIGPIPE'd ldconfig would end the
    # script without a word.
    path=$(ldconfig -p | awk -v l="$lib" '$1 == l && p == "" {p = $NF} END {print p}')
    [ -n "$path" ] || { bad "$lib: not in the ld cache"; continue; }
    pkg=$(dpkg -S "$(readlink -f "$path")" 2>/dev/null | head -1 | cut -d: -f1) || true
    [ -n "$pkg" ] || pkg=$(dpkg -S "$path" 2>/dev/null | head -1 | cut -d: -f1) || true
    [ -n "$pkg" ] || { bad "$lib ($path): no package owns it"; continue; }
    # The shlibs file may name a virtual package the owner provides (libspdlog1.10 provides
    # libspdlog1.10-fmt9): either satisfies the dependency.
    found=no
    # "$pkg:arch": with the package also installed for another architecture (multiarch, e.g. the
    # arm64 cross build's libraries) a bare name matches both, and their fields run together.
    for name in "$pkg" $(dpkg-query -W -f='${Provides}\n' "$pkg:$(dpkg --print-architecture)" 2>/dev/null |
                         tr ',' ' ' | sed 's/([^)]*)//g'); do
      case ", $depends, " in *", $name "*|*", $name,"*) found=yes ;; esac
    done
    [ "$found" = yes ] || bad "$(basename "$bin") needs $lib ($pkg), not in Depends"
  done
done
# Named too, so an empty NEEDED list cannot pass. libspdlog and libsystemd0 join through the
# loop above once the daemon calls them (the linker drops an unused library: --as-needed).
for want in libc6 libstdc++6 libfmt libyaml-cpp; do
  case ", $depends" in *", $want"*) ;; *) bad "Depends lacks $want" ;; esac
done
dpkg-deb --ctrl-tarfile "$deb" | tar -t | sed 's|^\./||' | sort >"$work/control-members"
for m in conffiles postinst prerm postrm; do grep -qx "$m" "$work/control-members" || bad "control member $m missing"; done
conffiles=$(dpkg-deb -I "$deb" conffiles) || true
for c in "$DL_CONFDIR/analyzer.yaml" "$DL_CONFDIR/vehicle.yaml"; do
  grep -qx "$c" <<<"$conffiles" || bad "$c not a conffile"
done
# Every file shipped under the config folder must be a conffile, and every conffile shipped.
dpkg-deb -c "$deb" | awk '{print $NF}' | sed 's|^\.||' | grep "^$DL_CONFDIR/.*[^/]\$" | sort >"$work/etc-files"
sort <<<"$conffiles" | diff -u - "$work/etc-files" || bad "conffiles differ from the files under $DL_CONFDIR"

root=$work/root
mkdir -p "$root/var/lib/dpkg/info" "$root/var/lib/dpkg/updates"
touch "$root/var/lib/dpkg/status"
dpkg_opts=(--root="$root" --force-script-chrootless --force-depends --log=/dev/null)
[ "$(id -u)" -eq 0 ] || dpkg_opts+=(--force-not-root)
dpkg "${dpkg_opts[@]}" -i "$deb" >"$work/dpkg-i.log" 2>&1 || { cat "$work/dpkg-i.log"; bad "dpkg -i failed"; }
status=$(dpkg-query --admindir="$root/var/lib/dpkg" -W -f '${Status}' drivelined 2>&1) || true
[ "$status" = "install ok installed" ] || bad "dpkg status after -i: $status"
out=$("$root$DL_BINDIR/drivelined" --version 2>&1) || true
[ "$out" = "drivelined $version" ] || bad "installed drivelined --version: $out"
"$root$DL_BINDIR/driveline" --help >/dev/null || bad "installed driveline --help"
"$here/verify_units.sh" --max-exposure 20 "$root" "$DL_UNITDIR/drivelined.service" || bad "installed drivelined.service fails verify"
"$here/verify_units.sh" "$root" "$DL_UNITDIR/vcan@.service" || bad "installed vcan@.service fails verify"

dpkg "${dpkg_opts[@]}" -r drivelined >"$work/dpkg-r.log" 2>&1 || { cat "$work/dpkg-r.log"; bad "dpkg -r failed"; }
[ ! -e "$root$DL_BINDIR/drivelined" ] || bad "dpkg -r left $DL_BINDIR/drivelined"
[ -f "$root$DL_CONFDIR/analyzer.yaml" ] || bad "dpkg -r removed a conffile"
dpkg "${dpkg_opts[@]}" --purge drivelined >"$work/dpkg-p.log" 2>&1 || { cat "$work/dpkg-p.log"; bad "dpkg --purge failed"; }
[ ! -e "$root$DL_CONFDIR/analyzer.yaml" ] || bad "dpkg --purge left the conffiles"

echo "test_deb: $(( $(date +%s) - start )) s in all"
exit $fail
