#!/usr/bin/python3
"""The demo's last table: what a controller received from drivelined, per gear, against the twin's truth.

usage: published_vs_truth.py DECODED.json TRUTH.json [TRUTH.json ...]

DECODED.json is `driveline rom decode --json`; each TRUTH.json a bundled recording's truth (their
gears are merged; a gear in several files takes the first). A figure the daemon withheld (too few
events, interval too wide, not converged) shows as '-'.
"""
import json
import sys


def cell(value, truth, digits):
    if value is None:
        return f"{'-':>8} {truth:8.{digits}f} {'':>7}"
    return f"{value:8.{digits}f} {truth:8.{digits}f} {100.0 * (value - truth) / truth:+6.2f}%"


def main(decoded_path, truth_paths):
    decoded = json.load(open(decoded_path))
    truth = {}
    for p in truth_paths:
        for g, t in json.load(open(p))["gears"].items():
            truth.setdefault(g, t)
    print("published ROM (locked clutch) against the twin's truth: received, truth, error; n = events behind it")
    print(f"{'gear':>4}  {'TI shuffle Hz':^25} {'n':>3}  {'TO shuffle Hz':^25} {'n':>3}  {'lash deg':^25} {'n':>3}")
    for g in sorted(truth, key=int):
        t, d = truth[g], decoded["gears"][g]
        n = lambda e: "-" if e["events"] is None else f"{int(e['events'])}"
        print(f"{g:>4}  {cell(d['ti']['freq_hz'], t['ti_freq_hz'], 3)} {n(d['ti']):>3}"
              f"  {cell(d['to']['freq_hz'], t['to_freq_hz'], 3)} {n(d['to']):>3}"
              f"  {cell(d['lash']['lash_deg'], t['lash_deg'], 2)} {n(d['lash']):>3}")
    bad = sum(m["crc_errors"] + m["sequence_errors"] for m in decoded["messages"].values())
    frames = sum(m["frames"] for m in decoded["messages"].values())
    print(f"{frames} ROM and event frames received, {bad} with a bad CRC or counter")


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2:])
