#!/usr/bin/python3
"""Compares two `driveline analyze --json` documents of one recording, made by two builds (the
host's and the aarch64 cross build under qemu-user, tools/cross_arm64.sh): the same events (type,
gear, lock-up state, time to the microsecond) and the same ROM, every number within 1e-4, relative
or absolute. Not to the bit: GCC contracts a*b+c into one fused multiply-add where the target has
it (aarch64 does, x86-64 without -mfma does not), and a shuffle fit carries that last-bit change
into its figure (seen: 4e-5 relative in a frequency, 6e-5 Hz in the spread of three).
Exit 1, naming the first difference, when they differ."""
import json
import math
import sys

REL = 1e-4


def numbers_differ(a, b, path, out):
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            out.append(f"{path}: keys {sorted(a)} vs {sorted(b)}")
            return
        for k in a:
            numbers_differ(a[k], b[k], f"{path}.{k}", out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{path}: {len(a)} vs {len(b)} items")
            return
        for i, (x, y) in enumerate(zip(a, b)):
            numbers_differ(x, y, f"{path}[{i}]", out)
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        if not math.isclose(a, b, rel_tol=REL, abs_tol=REL):
            out.append(f"{path}: {a!r} vs {b!r}")
    elif a != b:
        out.append(f"{path}: {a!r} vs {b!r}")


def main():
    host, arm, name = json.load(open(sys.argv[1])), json.load(open(sys.argv[2])), sys.argv[3]
    key = lambda e: (e["type"], e["gear"], e["lockup"], round(e["t_s"], 6))
    he, ae = [key(e) for e in host["events"]], [key(e) for e in arm["events"]]
    if he != ae:
        first = next((i for i, (x, y) in enumerate(zip(he, ae)) if x != y), min(len(he), len(ae)))
        sys.exit(f"{name}: events differ at #{first}: {he[first:first + 1]} vs {ae[first:first + 1]} "
                 f"({len(he)} vs {len(ae)} events)")
    diffs = []
    numbers_differ(host["rom"], arm["rom"], "rom", diffs)
    numbers_differ(host["events"], arm["events"], "events", diffs)
    if diffs:
        sys.exit(f"{name}: {len(diffs)} value(s) differ beyond {REL:g} (relative or absolute), first: {diffs[0]}")
    print(f"{name}: {len(he)} events and the ROM agree (host vs aarch64, within {REL:g})")


if __name__ == "__main__":
    main()
