#!/usr/bin/python3
"""The demo's last table: the ROM `driveline analyze` estimated, per gear, against the twin's truth.

usage: rom_vs_truth.py ANALYSIS.json TRUTH.json

The truth is the twin's linearisation with the lock-up clutch locked. Events with the clutch open
or slipping excite another mode (the engine inertia decouples), so a gear whose tip-ins all came
with the clutch open reads below its locked truth: that is the physics, not an estimator error.
"""
import json
import sys


def cell(est, truth, unit, digits):
    if est is None:
        return f"{'-':>8} {truth:8.{digits}f} {'':>7}"
    err = 100.0 * (est - truth) / truth if truth else float("nan")
    return f"{est:8.{digits}f} {truth:8.{digits}f} {err:+6.1f}%"


def main(analysis_path, truth_path):
    rom = json.load(open(analysis_path))["rom"]
    truth = json.load(open(truth_path))["gears"]
    print("ROM per gear against the twin's truth (estimate, truth, error; n = events averaged)")
    print(f"{'gear':>4}  {'TI shuffle Hz':^25} {'n':>2}  {'TO shuffle Hz':^25} {'n':>2}  {'lash deg':^25} {'n':>2}")
    for gear in sorted(truth, key=int):
        t = truth[gear]
        r = rom.get(gear, {})
        ti, to = r.get("ti", {}), r.get("to", {})
        print(f"{gear:>4}  {cell(ti.get('freq_hz'), t['ti_freq_hz'], 'Hz', 3)} {ti.get('n', 0):>2}"
              f"  {cell(to.get('freq_hz'), t['to_freq_hz'], 'Hz', 3)} {to.get('n', 0):>2}"
              f"  {cell(r.get('lash_deg'), t['lash_deg'], 'deg', 2)} {r.get('lash_n', 0):>2}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__.strip().splitlines()[2])
    main(sys.argv[1], sys.argv[2])
