#!/usr/bin/python3
"""The demo's last table: the ROM `driveline analyze` estimated, per gear, against the twin's truth.

usage: rom_vs_truth.py ANALYSIS.json TRUTH.json

The analysis files each shuffle decay by the lock-up clutch during it: the locked rows are held
against the twin's locked linearisation, the open rows (clutch open or slipping: the engine
inertia decouples, another mode) against its open-converter linearisation when the truth has it.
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
    print(f"{'gear':>4} {'lockup':<6}  {'TI shuffle Hz':^25} {'n':>2}  {'TO shuffle Hz':^25} {'n':>2}"
          f"  {'lash deg':^25} {'n':>2}")
    for gear in sorted(truth, key=int):
        t = truth[gear]
        r = rom.get(gear, {})
        ti, to = r.get("ti", {}), r.get("to", {})
        print(f"{gear:>4} {'locked':<6}  {cell(ti.get('freq_hz'), t['ti_freq_hz'], 'Hz', 3)} {ti.get('n', 0):>2}"
              f"  {cell(to.get('freq_hz'), t['to_freq_hz'], 'Hz', 3)} {to.get('n', 0):>2}"
              f"  {cell(r.get('lash_deg'), t['lash_deg'], 'deg', 2)} {r.get('lash_n', 0):>2}")
        # Decays with the lock-up clutch open or slipping: their own row, against the open-converter
        # truth when the truth file has it.
        tio, too = r.get("ti_open", {}), r.get("to_open", {})
        if tio.get("n", 0) + too.get("n", 0) > 0 and "ti_open_freq_hz" in t:
            print(f"{gear:>4} {'open':<6}  {cell(tio.get('freq_hz'), t['ti_open_freq_hz'], 'Hz', 3)} {tio.get('n', 0):>2}"
                  f"  {cell(too.get('freq_hz'), t['to_open_freq_hz'], 'Hz', 3)} {too.get('n', 0):>2}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__.strip().splitlines()[2])
    main(sys.argv[1], sys.argv[2])
