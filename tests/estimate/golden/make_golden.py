#!/usr/bin/python3
"""Golden vectors for tests/estimate (the FRF), made with Debian's python3-scipy / python3-numpy.

Run with the Debian interpreter:
    /usr/bin/python3 tests/estimate/golden/make_golden.py
It rewrites, next to itself:
  frf_signals.csv  a torque-like input x (Nm: broadband noise plus a ramp and two tones) and an
                   output y (g: x through a 5 Hz resonance and a 11 Hz mode, plus noise), 500 Hz,
                   4096 samples, fixed seed;
  frf_spectra.csv  scipy.signal.welch (Pxx, Pyy), csd (Pxy = conj(X) Y, real and imaginary),
                   coherence (Cxy) of those signals and H1 = Pxy / Pxx, with nperseg 512,
                   noverlap 256, window 'hann', detrend 'constant', scaling 'density';
  frf_pooled.csv   two TI-like windows of those signals, [0, 1500) and [1700, 4096) (unequal,
                   not on the whole signal's segment grid): each window's scipy welch/csd, pooled
                   as the segment-count-weighted mean (S_a P_a + S_b P_b) / (S_a + S_b), which is
                   the mean over every segment of both; the segment counts S come from
                   scipy.signal.spectrogram (one column per segment), coherence and H1 from the
                   pooled densities.
"""
import os

import numpy as np
import scipy
import scipy.signal as ss

HERE = os.path.dirname(os.path.abspath(__file__))
FS = 500.0
N = 4096
NPERSEG = 512
NOVERLAP = 256


def signals():
    rng = np.random.default_rng(20240611)
    t = np.arange(N) / FS
    x = 40.0 * rng.standard_normal(N) + 30.0 * t + 25.0 * np.sin(2 * np.pi * 3.1 * t) + 10.0 * np.sin(2 * np.pi * 17.0 * t)
    # Output: a 5 Hz (zeta 0.1) resonance and an 11 Hz (zeta 0.05) mode, bilinear, plus noise.
    def resonance(f0, zeta, gain):
        w0 = 2 * np.pi * f0
        b, a = ss.bilinear([gain * w0 * w0], [1.0, 2 * zeta * w0, w0 * w0], fs=FS)
        return b, a
    b1, a1 = resonance(5.0, 0.1, 1e-3)
    b2, a2 = resonance(11.0, 0.05, 3e-4)
    y = ss.lfilter(b1, a1, x) + ss.lfilter(b2, a2, x) + 0.004 * rng.standard_normal(N)
    return t, x, y


def main():
    t, x, y = signals()
    kw = dict(fs=FS, window='hann', nperseg=NPERSEG, noverlap=NOVERLAP, detrend='constant', scaling='density')
    f, pxx = ss.welch(x, **kw)
    _, pyy = ss.welch(y, **kw)
    _, pxy = ss.csd(x, y, **kw)
    _, cxy = ss.coherence(x, y, fs=FS, window='hann', nperseg=NPERSEG, noverlap=NOVERLAP, detrend='constant')
    h1 = pxy / pxx
    with open(os.path.join(HERE, 'frf_signals.csv'), 'w') as fh:
        fh.write(f'# made by make_golden.py with scipy {scipy.__version__}, numpy {np.__version__}\n')
        fh.write('t_s,x_nm,y_g\n')
        for row in zip(t, x, y):
            fh.write(','.join(repr(float(v)) for v in row) + '\n')
    with open(os.path.join(HERE, 'frf_spectra.csv'), 'w') as fh:
        fh.write(f'# scipy.signal welch/csd/coherence, fs {FS}, nperseg {NPERSEG}, noverlap {NOVERLAP}, hann, '
                 f'detrend constant, density; scipy {scipy.__version__}\n')
        fh.write('f_hz,pxx,pyy,pxy_re,pxy_im,cxy,h1_re,h1_im\n')
        for row in zip(f, pxx, pyy, pxy.real, pxy.imag, cxy, h1.real, h1.imag):
            fh.write(','.join(repr(float(v)) for v in row) + '\n')

    write_pooled(x, y, kw)


POOLED_WINDOWS = ((0, 1500), (1700, 4096))


def write_pooled(x, y, kw):
    total = None
    count = 0
    for a, b in POOLED_WINDOWS:
        xa, ya = x[a:b], y[a:b]
        f, pxx = ss.welch(xa, **kw)
        _, pyy = ss.welch(ya, **kw)
        _, pxy = ss.csd(xa, ya, **kw)
        _, seg_t, _ = ss.spectrogram(xa, fs=FS, window='hann', nperseg=NPERSEG, noverlap=NOVERLAP, mode='psd')
        s = len(seg_t)
        part = np.array([pxx, pyy, pxy.real, pxy.imag]) * s
        total = part if total is None else total + part
        count += s
    pxx, pyy, pxy = total[0] / count, total[1] / count, (total[2] + 1j * total[3]) / count
    cxy = np.abs(pxy) ** 2 / (pxx * pyy)
    h1 = pxy / pxx
    with open(os.path.join(HERE, 'frf_pooled.csv'), 'w') as fh:
        fh.write(f'# windows {list(POOLED_WINDOWS)} of frf_signals.csv, {count} segments in all; scipy welch/csd per window, '
                 f'pooled by segment count; scipy {scipy.__version__}\n')
        fh.write('f_hz,pxx,pyy,pxy_re,pxy_im,cxy,h1_re,h1_im\n')
        for row in zip(f, pxx, pyy, pxy.real, pxy.imag, cxy, h1.real, h1.imag):
            fh.write(','.join(repr(float(v)) for v in row) + '\n')


if __name__ == '__main__':
    main()
