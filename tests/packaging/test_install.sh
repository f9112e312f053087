#!/usr/bin/env bash
# test_install.sh BUILD_DIR ROOT: `DESTDIR=ROOT cmake --install BUILD_DIR`, then the FHS layout,
# every path a config names resolves inside ROOT, and both units pass verify_units.sh.
set -euo pipefail
build=$1 root=$2
here=$(dirname "$0")
rm -rf "$root"
DESTDIR="$root" cmake --install "$build" >/dev/null
fail=0
for f in usr/bin/drivelined usr/bin/driveline \
         etc/drivelined/analyzer.yaml etc/drivelined/vehicle.yaml \
         usr/share/drivelined/dbc/vehicle.dbc \
         usr/share/drivelined/recordings/mixed_drive.log.xz usr/share/drivelined/recordings/mixed_drive.truth.json \
         lib/systemd/system/drivelined.service lib/systemd/system/vcan@.service; do
  [ -e "$root/$f" ] || { echo "test_install: /$f not installed"; fail=1; }
done
# An installed config may name a DBC or another config: absolute, it must exist in ROOT;
# relative, beside the config.
for cfg in "$root"/etc/drivelined/*.yaml; do
  while read -r key value; do
    case $value in
      /*) target=$root$value ;;
      *) target=$(dirname "$cfg")/$value ;;
    esac
    [ -e "$target" ] || { echo "test_install: ${cfg#"$root"}: $key $value does not resolve"; fail=1; }
  done < <(sed -n -E 's/^[[:space:]]*(dbc|analyzer|[a-z_]*_dbc):[[:space:]]*([^[:space:]#]+).*/\1 \2/p' "$cfg")
done
"$root/usr/bin/drivelined" --version | grep -q '^drivelined [0-9]' || { echo "test_install: drivelined --version"; fail=1; }
"$here/verify_units.sh" --max-exposure 20 "$root" drivelined.service || fail=1
"$here/verify_units.sh" "$root" vcan@.service || fail=1  # root with CAP_NET_ADMIN: exposed by design
exit $fail
