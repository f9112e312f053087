#!/usr/bin/python3
"""Plot one tip-in / tip-out (TITO) run of the digital twin from a `driveline sweep --trace` CSV.

    build/.../bin/driveline sweep --config config/vehicle.yaml --gear 3 --trace build/tito.csv
    /usr/bin/python3 tools/twin/plot_tito.py build/tito.csv build/tito.png

Panels (shared time axis): speeds at the TIS plane (engine, TIS, TOS x gear ratio, differential
x gear x final drive, rear wheels x gear x final drive); the same speeds minus the wheels' so the
shuffle and the lash crossings are visible; engine and prop-shaft torque; seat-track +X
acceleration; the contact side of each lash element (+1 drive, 0 in the gap, -1 coast) with
its position in the gap; and, below, that position zoomed on each torque reversal so the order in
which the lashes close can be read. Event times (pedal crossing 5 %, Eq. 8) are marked. The front
(4WD) lash elements are left out of a 2WD run.
"""
import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

LASH = [("transmission", "transmission"), ("prop_spline", "prop spline"), ("differential", "differential"),
        ("transfer_chain", "transfer chain"), ("front_differential", "front diff.")]


def events(t, pedal):
    above = pedal > 0.05
    out = []
    for i in np.nonzero(above[1:] != above[:-1])[0]:
        out.append((t[i + 1], "TI" if above[i + 1] else "TO"))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("trace")
    ap.add_argument("png")
    ap.add_argument("--t0", type=float, default=None, help="start of the plotted span (s)")
    ap.add_argument("--t1", type=float, default=None, help="end of the plotted span (s)")
    a = ap.parse_args()
    d = np.genfromtxt(a.trace, delimiter=",", names=True)
    t = d["t_s"]
    keep = np.ones_like(t, dtype=bool)
    if a.t0 is not None:
        keep &= t >= a.t0
    if a.t1 is not None:
        keep &= t <= a.t1
    d = d[keep]
    t = d["t_s"]
    ev = events(t, d["pedal"])
    awd = bool(d["awd"][0])
    lashes = [(k, n) for k, n in LASH[: 5 if awd else 3] if np.any(d["lash_%s_half_gap_deg" % k] > 0)]

    fig = plt.figure(figsize=(12, 17))
    gs = fig.add_gridspec(6, 2, height_ratios=[2, 2, 1.5, 1.5, 1.8, 1.8])
    ax = [fig.add_subplot(gs[0, :])]
    ax += [fig.add_subplot(gs[i, :], sharex=ax[0]) for i in range(1, 5)]
    zoom = [fig.add_subplot(gs[5, 0]), fig.add_subplot(gs[5, 1])]
    speeds = [("engine_rpm", "engine"), ("tis_rpm", "TIS"), ("tos_tis_rpm", "TOS x i_g"),
              ("diff_tis_rpm", "diff. x i_g i_fd"), ("wheel_tis_rpm", "wheels x i_g i_fd")]
    for col, name in speeds:
        ax[0].plot(t, d[col], lw=1, label=name)
        ax[1].plot(t, d[col] - d["wheel_tis_rpm"], lw=1, label=name)
    ax[0].set_ylabel("speed at TIS plane (rpm)")
    ax[0].legend(loc="upper left", ncol=5, fontsize=8)
    ax[1].set_ylabel("speed - wheels x ratio (rpm)")
    ax[1].legend(loc="upper left", ncol=5, fontsize=8)

    ax[2].plot(t, d["prop_torque_nm"], lw=1.2, label="prop shaft")
    ax[2].plot(t, d["engine_torque_nm"], lw=1, label="engine (delivered)")
    ax[2].plot(t, d["torque_request_nm"], lw=1, ls="--", label="ECU request (ramp-limited)")
    ax[2].axhline(0, color="k", lw=0.5)
    ax[2].set_ylabel("torque (Nm)")
    ax[2].legend(loc="upper left", ncol=3, fontsize=8)

    ax[3].plot(t, d["seat_accel_mps2"], lw=1, color="tab:olive")
    ax[3].axhline(0, color="k", lw=0.5)
    ax[3].set_ylabel("seat-track +X (m/s$^2$)")

    for j, (k, name) in enumerate(lashes):
        off = -3.0 * j
        c = d["lash_%s_contact" % k]
        pos = d["lash_%s_deg" % k] / np.maximum(d["lash_%s_half_gap_deg" % k], 1e-12)
        line, = ax[4].step(t, off + c, where="post", lw=1.6, label="%s contact" % name)
        ax[4].plot(t, off + np.clip(pos, -1.4, 1.4), lw=0.7, ls=":", color=line.get_color())
        ax[4].text(t[0], off + 1.15, name, fontsize=8, color=line.get_color())
    ax[4].set_yticks([y for j in range(len(lashes)) for y in (-3.0 * j - 1, -3.0 * j, -3.0 * j + 1)])
    ax[4].set_yticklabels(["coast", "gap", "drive"] * len(lashes), fontsize=7)
    ax[4].set_ylabel("lash: contact (solid), deflection / half gap (dotted)")
    ax[4].set_xlabel("time (s)")

    # Zoom on each reversal: position in the gap (-1 coast face, +1 drive face) of every element.
    moving = np.zeros_like(t, dtype=bool)
    for k, _ in lashes:
        c = d["lash_%s_contact" % k]
        moving[1:] |= c[1:] != c[:-1]
    reversals = [(te, kind) for te, kind in ev][:2]
    for z, (te, kind) in zip(zoom, reversals):
        title = "tip-in: coast -> drive" if kind == "TI" else "tip-out: drive -> coast"
        after = np.nonzero(moving & (t > te))[0]
        if len(after) == 0:
            continue
        t0 = t[after[0]]
        m = (t >= t0 - 0.02) & (t <= t0 + 0.09)
        for k, name in lashes:
            pos = d["lash_%s_deg" % k] / np.maximum(d["lash_%s_half_gap_deg" % k], 1e-12)
            z.plot(t[m], np.clip(pos[m], -1.6, 1.6), lw=1.3, label=name)
        z.axhline(1, color="k", lw=0.5)
        z.axhline(-1, color="k", lw=0.5)
        z.set_title("%s (lash face at +-1)" % title, fontsize=9)
        z.set_xlabel("time (s)")
        z.set_ylabel("deflection / half gap")
        z.grid(alpha=0.3)
        z.legend(fontsize=8)

    for axis in ax:
        axis.grid(alpha=0.3)
        for te, kind in ev:
            axis.axvline(te, color="r" if kind == "TO" else "g", lw=0.8, ls="--")
    for te, kind in ev:
        ax[0].text(te, ax[0].get_ylim()[1], " " + kind, color="r" if kind == "TO" else "g", va="top")
    gear = int(d["gear"][0])
    fig.suptitle("Digital twin TITO run, gear %d, %.0f km/h at start" % (gear, d["vehicle_speed_kph"][0]))
    fig.tight_layout(rect=(0, 0, 1, 0.985))
    fig.savefig(a.png, dpi=110)


if __name__ == "__main__":
    main()
