#!/usr/bin/python3
"""Golden band energies for explain::band_energy (lib/explain/locate.hpp), from scipy.

Each case: a signal x at rate fs, its one-sided periodogram as
scipy.signal.periodogram(x, fs, window='hann', detrend='constant', scaling='spectrum')
computes it, and the sums of its bins per band (lo <= f < hi; `above` to Nyquist inclusive) and
over every bin. The signals are written out in full, so the test reads them instead of
regenerating them. Run from the repository root:
    /usr/bin/python3 tools/explain/make_locate_golden.py > tests/explain/golden/band_energy.json
"""
import json
import sys

import numpy as np
from scipy import signal

BANDS = [("slow", 0.0, 0.8), ("body", 0.8, 1.5), ("shuffle", 2.0, 8.0), ("pitch", 9.0, 13.0),
         ("above", 13.0, np.inf)]


def case(name, x, fs):
    f, p = signal.periodogram(x, fs, window="hann", detrend="constant", scaling="spectrum")
    bands = {b: float(p[(f >= lo) & (f < hi)].sum()) for b, lo, hi in BANDS}
    return {"name": name, "rate_hz": fs, "x": [float(v) for v in x], "band": bands, "total": float(p.sum())}


def main():
    rng = np.random.default_rng(20261217)
    cases = []
    fs = 500.0
    t = np.arange(1750) / fs  # 3.5 s, the locate window at the analysis grid rate
    x = (300.0 + 40.0 * np.sin(2 * np.pi * 4.1 * t) * np.exp(-0.8 * t) + 5.0 * np.sin(2 * np.pi * 1.1 * t + 0.3)
         + 2.0 * np.sin(2 * np.pi * 11.0 * t) + 0.5 * rng.standard_normal(t.size) + 3.0 * t)
    cases.append(case("shuffle_decay_even", x, fs))
    t = np.arange(351) / 100.0  # odd length: no Nyquist bin
    x = 0.2 * np.sin(2 * np.pi * 0.5 * t) + 0.1 * np.sin(2 * np.pi * 30.0 * t) + 0.05 * rng.standard_normal(t.size)
    cases.append(case("odd_length", x, 100.0))
    x = rng.standard_normal(64)  # white noise, short
    cases.append(case("white_short", x, 50.0))
    json.dump({"source": "tools/explain/make_locate_golden.py", "scipy": __import__("scipy").__version__,
               "cases": cases}, sys.stdout, indent=None)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
