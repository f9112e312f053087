#!/usr/bin/python3
"""Golden vectors for tests/dsp, made with Debian's python3-scipy / python3-numpy.

Run from anywhere with /usr/bin/python3 (the Debian interpreter, not a virtualenv):
    /usr/bin/python3 tests/dsp/golden/make_golden.py
It rewrites, next to itself:
  filters.json   scipy.signal iirfilter(output='sos') designs: SOS coefficients, the complex
                 frequency response and the group delay (mpmath, see group_delay_sos) at a few
                 frequencies, and sosfilt (zero initial state), sosfilt with the steady-state
                 start (sosfilt_zi * x[0]) and sosfiltfilt outputs for one shared test signal.
  iso_analog.csv the Annex A analogue weightings |H(f)| computed here independently, at the
                 exact third-octave frequencies 10^(n/10) from 0.02 Hz to 400 Hz.
  vdv_signals.csv, vdv_windows.csv
                 a synthetic seat acceleration (g), propeller-shaft torque (Nm) and output speed
                 (rpm) at 500 Hz, plus white noise (g) up to Nyquist, and per 1.5 s window (75 %
                 overlap) the VDV (Eq. 20), the torque dose, TWVDV in both forms (Eq. 22 product,
                 code's geometric mean), the VDV of the TOSSd estimate (Eq. 21) and of the noise,
                 all with an independent weighting: the exact Annex A analogue response applied
                 by FFT (weight_exact), not the C++ per-section digital design.
The ISO 2631-1 Table 3/4 values (iso_table.csv) are transcribed, not computed: see that file.
"""
import json
import os

import numpy as np
import scipy
import scipy.signal as ss

HERE = os.path.dirname(os.path.abspath(__file__))
FS_VDV = 500.0


def g(v):
    """Round to the precision written to the files, so both sides use identical inputs."""
    return np.array([float(f"{x:.10g}") for x in np.asarray(v, dtype=float)])


# ---------------------------------------------------------------- filters
FILTER_CASES = [
    # family, band, order, fs, edges (Hz), rs (dB, Chebyshev II)
    ("butterworth", "lowpass", 1, 500.0, [5.0], 0),
    ("butterworth", "lowpass", 2, 500.0, [10.0], 0),
    ("butterworth", "lowpass", 4, 500.0, [20.0], 0),
    ("butterworth", "lowpass", 5, 1000.0, [50.0], 0),
    ("butterworth", "lowpass", 8, 500.0, [30.0], 0),
    ("butterworth", "highpass", 3, 250.0, [1.0], 0),
    ("butterworth", "highpass", 4, 500.0, [0.5], 0),
    ("butterworth", "bandpass", 1, 500.0, [3.0, 12.0], 0),
    ("butterworth", "bandpass", 2, 500.0, [2.0, 8.0], 0),
    ("butterworth", "bandpass", 3, 100.0, [1.0, 20.0], 0),
    ("chebyshev2", "lowpass", 1, 500.0, [20.0], 30.0),
    ("chebyshev2", "lowpass", 4, 500.0, [30.0], 40.0),
    ("chebyshev2", "lowpass", 5, 1000.0, [100.0], 60.0),
    ("chebyshev2", "highpass", 3, 250.0, [5.0], 30.0),
    ("chebyshev2", "highpass", 6, 500.0, [2.0], 50.0),
    ("chebyshev2", "bandpass", 4, 500.0, [2.0, 10.0], 40.0),
    ("chebyshev2", "bandpass", 3, 200.0, [5.0, 15.0], 35.0),
]


def test_signal(n=256):
    rng = np.random.default_rng(20240604)
    t = np.arange(n) / 500.0
    x = 0.5 * rng.standard_normal(n) + 2.0 * np.sin(2 * np.pi * 4.0 * t) + 1.5
    x[n // 2:] += 3.0  # a step, so the filters' transients show
    return g(x)


def r12(v):
    return [float(f"{x:.13g}") for x in np.asarray(v, dtype=float)]


def group_delay_sos(sos, freqs, fs):
    """-d(phase)/d(omega) of the cascade in samples, by mpmath's numerical derivative of the phase
    at 40 digits. (scipy.signal.group_delay on each section agrees to ~1e-9 in general but loses
    about six digits when poles sit close to z = 1, as in the 0.125 Hz high-pass at 500 Hz.)"""
    import mpmath
    mpmath.mp.dps = 40
    rows = [[mpmath.mpf(float(v)) for v in s] for s in sos]

    def phase(w):
        e1 = mpmath.expj(-w)
        e2 = mpmath.expj(-2 * w)
        total = mpmath.mpf(0)
        for b0, b1, b2, a0, a1, a2 in rows:
            total += mpmath.arg(b0 + b1 * e1 + b2 * e2) - mpmath.arg(a0 + a1 * e1 + a2 * e2)
        return total

    return [float(-mpmath.diff(phase, 2 * mpmath.pi * mpmath.mpf(f) / fs)) for f in freqs]


def make_filters():
    x = test_signal()
    cases = []
    for family, band, order, fs, edges, rs in FILTER_CASES:
        wn = edges[0] if len(edges) == 1 else edges
        ftype = "butter" if family == "butterworth" else "cheby2"
        sos = ss.iirfilter(order, wn, rs=rs if rs else None, btype=band, ftype=ftype, output="sos", fs=fs)
        top = edges[-1]
        freqs = sorted({0.0, 0.25 * edges[0], edges[0], 0.5 * (edges[0] + top), top, 1.5 * top,
                        3.0 * top, 0.45 * fs})
        # DC is left out where the design has zeros at z = 1: the group delay is singular there.
        freqs = [f for f in freqs if f < fs / 2 and (band == "lowpass" or f > 0)]
        _, h = ss.sosfreqz(sos, worN=freqs, fs=fs)
        zi = ss.sosfilt_zi(sos)
        cases.append({
            "family": family, "band": band, "order": order, "fs": fs, "edges": edges, "rs": rs,
            "sos": sos.tolist(),
            "freqs": freqs, "h_re": h.real.tolist(), "h_im": h.imag.tolist(),
            "group_delay_samples": group_delay_sos(sos, freqs, fs),
            "sosfilt": r12(ss.sosfilt(sos, x)),
            "sosfilt_steady": r12(ss.sosfilt(sos, x, zi=zi * x[0])[0]),
            "sosfiltfilt": r12(ss.sosfiltfilt(sos, x)),
            "padlen": 3 * (2 * len(sos) + 1 - min(int((sos[:, 2] == 0).sum()), int((sos[:, 5] == 0).sum()))),
        })
    doc = {"scipy": scipy.__version__, "numpy": np.__version__, "x": x.tolist(), "cases": cases}
    with open(os.path.join(HERE, "filters.json"), "w") as f:
        json.dump(doc, f, indent=None, separators=(",", ":"))
        f.write("\n")


# ---------------------------------------------------------------- ISO 2631-1 analogue weightings
INF = np.inf
ISO = {  # ISO 2631-1:1997 Table A.2 (= ISO 8041 Table 3.1)
    "Wk": dict(f1=0.4, f2=100, f3=12.5, f4=12.5, q4=0.63, f5=2.37, q5=0.91, f6=3.35, q6=0.91),
    "Wd": dict(f1=0.4, f2=100, f3=2.0, f4=2.0, q4=0.63, f5=INF, q5=1, f6=INF, q6=1),
    "Wf": dict(f1=0.08, f2=0.63, f3=INF, f4=0.25, q4=0.86, f5=0.0625, q5=0.80, f6=0.1, q6=0.80),
    "Wc": dict(f1=0.4, f2=100, f3=8.0, f4=8.0, q4=0.63, f5=INF, q5=1, f6=INF, q6=1),
    "We": dict(f1=0.4, f2=100, f3=1.0, f4=1.0, q4=0.63, f5=INF, q5=1, f6=INF, q6=1),
    "Wj": dict(f1=0.4, f2=100, f3=INF, f4=INF, q4=1, f5=3.75, q5=0.91, f6=5.32, q6=0.91),
}


def iso_sections(w):
    """Annex A as (numerator, denominator) polynomials in s (rad/s), highest power first."""
    q = np.sqrt(0.5)
    tp = 2 * np.pi
    out = []
    w1 = tp * w["f1"]
    out.append(([1.0, 0.0, 0.0], [1.0, w1 / q, w1 * w1]))
    w2 = tp * w["f2"]
    out.append(([w2 * w2], [1.0, w2 / q, w2 * w2]))
    if np.isfinite(w["f4"]):
        w4 = tp * w["f4"]
        num = [w4 * w4 / (tp * w["f3"]), w4 * w4] if np.isfinite(w["f3"]) else [w4 * w4]
        out.append((num, [1.0, w4 / w["q4"], w4 * w4]))
    if np.isfinite(w["f5"]):
        w5, w6 = tp * w["f5"], tp * w["f6"]
        out.append(([1.0, w5 / w["q5"], w5 * w5], [1.0, w6 / w["q6"], w6 * w6]))
    return out


def iso_analog(w, f):
    s = 1j * 2 * np.pi * np.asarray(f, dtype=float)
    h = np.ones_like(s)
    for num, den in iso_sections(w):
        h = h * np.polyval(num, s) / np.polyval(den, s)
    return h


def make_iso_analog():
    freqs = [10 ** (n / 10) for n in range(-17, 27)]  # 0.02 .. 400 Hz
    with open(os.path.join(HERE, "iso_analog.csv"), "w") as f:
        f.write("# |H(f)| of the ISO 2631-1 Annex A analogue weightings, computed by make_golden.py\n")
        f.write("weighting,f_hz,magnitude\n")
        for name, w in ISO.items():
            for fr, h in zip(freqs, np.abs(iso_analog(w, freqs))):
                f.write(f"{name},{fr:.17g},{h:.17g}\n")


# ---------------------------------------------------------------- VDV, TOSSd, TWVDV
TIRE_RADIUS_M, FINAL_DRIVE, EFF = 0.39, 3.73, 1.0
WINDOW_S, OVERLAP = 1.5, 0.75


def weight_exact(x, w, fs):
    """The exact Annex A response applied in the frequency domain: the samples are read as a
    band-limited signal (the Shannon interpretation a digital weighting has to honour), padded with
    a minute of their first and last values so the filter starts in steady state (like the C++
    filter's priming) and the circular wrap-around dies out before it reaches the signal.
    (A first-order-hold discretisation, cont2discrete method='foh', was tried and rejected as the
    reference: it is exact for a piecewise-linear input, whose linear interpolation droops by
    sinc^2(f/fs), 1-2 % at 20-40 Hz, which a differenced torque shows.)"""
    x = np.asarray(x, dtype=float)
    pad = int(60 * fs)
    ext = np.concatenate([np.full(pad, x[0]), x, np.full(pad, x[-1])])
    nfft = 1 << int(np.ceil(np.log2(len(ext))))
    f = np.fft.rfftfreq(nfft, 1.0 / fs)
    y = np.fft.irfft(np.fft.rfft(ext, nfft) * iso_analog(w, f), nfft)
    return y[pad:pad + len(x)]


def vdv_windows(aw, fs):
    n = int(np.floor(WINDOW_S * fs + 0.5))
    hop = max(1, int(np.floor(n * (1 - OVERLAP) + 0.5)))
    starts = list(range(0, len(aw) - n + 1, hop))
    return starts, [(np.sum(aw[s:s + n] ** 4) / fs) ** 0.25 for s in starts]


def make_vdv():
    fs = FS_VDV
    n = int(6.0 * fs)
    t = np.arange(n) / fs
    rng = np.random.default_rng(7)
    # Torque: coast, a tip-in ramp at 1.2 s with a 4.5 Hz shuffle, a tip-out at 3.8 s.
    ramp_in = np.clip((t - 1.2) / 0.15, 0, 1)
    ramp_out = np.clip((t - 3.8) / 0.2, 0, 1)
    shuffle = (np.exp(-(t - 1.35) * 2.5) * np.sin(2 * np.pi * 4.5 * (t - 1.35)) * (t > 1.35)
               - 0.7 * np.exp(-(t - 4.0) * 3.0) * np.sin(2 * np.pi * 4.2 * (t - 4.0)) * (t > 4.0))
    torque = -40 + 340 * ramp_in - 300 * ramp_out + 60 * shuffle + 3 * rng.standard_normal(n)
    # Seat acceleration (g): follows the shuffle, plus road noise and a 1 Hz body mode.
    accel = (0.05 * shuffle + 0.01 * np.sin(2 * np.pi * 1.1 * t) + 0.004 * rng.standard_normal(n)
             + 0.02 * ramp_in - 0.015 * ramp_out)
    # Output speed (rpm): vehicle acceleration integrated, plus the shuffle.
    toss = 1200 + 150 * np.cumsum(0.02 * ramp_in - 0.015 * ramp_out) / fs * 60 + 8 * shuffle
    # Band-limit the vehicle signals to 40 Hz as CAN cycles of 10 ms do (zero-phase, so nothing
    # shifts). A separate white-noise channel keeps content up to Nyquist, where the digital
    # weighting is least like the analogue one.
    band = ss.butter(8, 40.0, fs=fs, output="sos")
    accel, torque, toss = (g(ss.sosfiltfilt(band, v)) for v in (accel, torque, toss))
    white = g(0.05 * rng.standard_normal(n))

    w = ISO["Wk"]
    aw = weight_exact(accel, w, fs)
    dtq = np.concatenate([[0.0], np.diff(torque)])  # backward difference per sample
    tw = weight_exact(dtq, w, fs)
    xdd = 2 * np.pi * TIRE_RADIUS_M * EFF / (60 * FINAL_DRIVE) * np.concatenate([[0.0], np.diff(toss)]) * fs
    xw = weight_exact(xdd / 9.80665, w, fs)
    aw_written = g(aw)

    starts, v_a = vdv_windows(aw, fs)
    _, v_t = vdv_windows(tw, fs)
    _, v_x = vdv_windows(xw, fs)
    _, v_ref = vdv_windows(aw_written, fs)
    _, v_w = vdv_windows(weight_exact(white, w, fs), fs)
    with open(os.path.join(HERE, "vdv_signals.csv"), "w") as f:
        f.write(f"# fs_hz={fs:g} tire_radius_m={TIRE_RADIUS_M} final_drive={FINAL_DRIVE} eff={EFF}\n")
        f.write("accel_g,torque_nm,toss_rpm,accel_wk_ref,white_g\n")
        for row in zip(accel, torque, toss, aw_written, white):
            f.write(",".join(f"{v:.10g}" for v in row) + "\n")
    with open(os.path.join(HERE, "vdv_windows.csv"), "w") as f:
        f.write(f"# window_s={WINDOW_S} overlap={OVERLAP}; vdv_ref = VDV of the accel_wk_ref column\n")
        f.write("first_sample,vdv_accel,vdv_torque,twvdv_product,twvdv_geometric,vdv_tossd_g,vdv_ref,vdv_white\n")
        for s, a, q, x, r, wh in zip(starts, v_a, v_t, v_x, v_ref, v_w):
            f.write(f"{s},{a:.12g},{q:.12g},{a * q:.12g},{np.sqrt(a * q):.12g},{x:.12g},{r:.15g},{wh:.12g}\n")


if __name__ == "__main__":
    make_filters()
    make_iso_analog()
    make_vdv()
