#!/usr/bin/env bash
# test_install.sh BUILD_DIR ROOT: `DESTDIR=ROOT cmake --install BUILD_DIR`, then the layout,
# every path a config names resolves inside ROOT, and both units pass verify_units.sh.
# The folders come from the build's configuration (DL_PREFIX, DL_BINDIR, DL_CONFDIR, DL_DATADIR,
# DL_UNITDIR); with the prefix /usr they must be the FHS places the package promises.
set -euo pipefail
build=$1 root=$2
here=$(dirname "$0")
fail=0
if [ "$DL_PREFIX" = /usr ]; then
  got="$DL_BINDIR $DL_CONFDIR $DL_DATADIR $DL_UNITDIR"
  want="/usr/bin /etc/drivelined /usr/share/drivelined /lib/systemd/system"
  [ "$got" = "$want" ] || { echo "test_install: prefix /usr installs to $got, not $want"; fail=1; }
fi
rm -rf "$root"
DESTDIR="$root" cmake --install "$build" >/dev/null
for f in "$DL_BINDIR/drivelined" "$DL_BINDIR/driveline" \
         "$DL_CONFDIR/analyzer.yaml" "$DL_CONFDIR/vehicle.yaml" "$DL_DATADIR/dbc/vehicle.dbc" \
         "$DL_DATADIR/recordings/mixed_drive.log.xz" "$DL_DATADIR/recordings/mixed_drive.truth.json" \
         "$DL_UNITDIR/drivelined.service" "$DL_UNITDIR/vcan@.service"; do
  [ -e "$root$f" ] || { echo "test_install: $f not installed"; fail=1; }
done
# An installed config may name a DBC or another config: absolute, it must exist in ROOT;
# relative, beside the config.
for cfg in "$root$DL_CONFDIR"/*.yaml; do
  while read -r key value; do
    case $value in
      /*) target=$root$value ;;
      *) target=$(dirname "$cfg")/$value ;;
    esac
    [ -e "$target" ] || { echo "test_install: ${cfg#"$root"}: $key $value does not resolve"; fail=1; }
  done < <(sed -n -E 's/^[[:space:]]*(dbc|analyzer|[a-z_]*_dbc):[[:space:]]*([^[:space:]#]+).*/\1 \2/p' "$cfg")
done
"$root$DL_BINDIR/drivelined" --version | grep -q '^drivelined [0-9]' || { echo "test_install: drivelined --version"; fail=1; }
"$here/verify_units.sh" --max-exposure 20 "$root" "$DL_UNITDIR/drivelined.service" || fail=1
"$here/verify_units.sh" "$root" "$DL_UNITDIR/vcan@.service" || fail=1  # root with CAP_NET_ADMIN: exposed by design
exit $fail
