#!/usr/bin/python3
"""Render `driveline explain --json` evidence to PNG: for each of the worst held-out events, the
recorded traces against the replay before and after the added physics, and the residual
amplitude spectra before and after (issue 10 step 4). matplotlib (Debian python3-matplotlib).

usage: tools/explain/plot_explain.py explain.json out_prefix [--channels tis_rpm,prop_torque_nm,...]
writes out_prefix_event<N>.png per event and prints the file names.
"""
import argparse
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("json")
    ap.add_argument("prefix")
    ap.add_argument("--channels", default="tis_rpm,prop_torque_nm,seat_accel_mps2")
    a = ap.parse_args()
    try:
        with open(a.json) as f:
            j = json.load(f)
    except (OSError, ValueError) as e:
        sys.exit(f"{a.json}: {e}")
    if "evidence" not in j:
        sys.exit(f"{a.json}: no 'evidence' (written by driveline explain without --replay-only)")
    names = [f["effect"] for f in j.get("findings", [])]
    title_tail = ("added: " + ", ".join(names)) if names else "nothing added"
    wanted = a.channels.split(",")
    for ev in j["evidence"]:
        traces = [t for t in ev["traces"] if t["channel"] in wanted]
        spectra = {s["channel"]: s for s in ev["spectra"]}
        if not traces:
            continue
        fig, axes = plt.subplots(len(traces), 2, figsize=(13, 4.4 * len(traces)), squeeze=False,
                                 gridspec_kw={"width_ratios": [2.2, 1]})
        for row, t in enumerate(traces):
            ax = axes[row][0]
            nan = float("nan")
            clean = lambda v: [nan if x is None else x for x in v]  # noqa: E731
            # The traces overlay within a line width; what the physics changed is in the residual,
            # drawn below each trace on its own axis.
            rec, bef, aft = clean(t["recorded"]), clean(t["before"]), clean(t["after"])
            ax.plot(ev["t_s"], rec, color="black", lw=1.2, label="recorded")
            ax.plot(ev["t_s"], bef, color="tab:red", lw=1.0, ls="--", label="twin as given")
            ax.plot(ev["t_s"], aft, color="tab:blue", lw=1.0, label="twin + found physics")
            ax.set_ylabel(t["channel"])
            inset = ax.inset_axes([0.0, -0.42, 1.0, 0.34], sharex=ax)
            inset.plot(ev["t_s"], [r - b for r, b in zip(rec, bef)], color="tab:red", lw=0.9, ls="--")
            inset.plot(ev["t_s"], [r - a for r, a in zip(rec, aft)], color="tab:blue", lw=0.9)
            inset.axhline(0.0, color="0.6", lw=0.5)
            inset.set_ylabel("residual", fontsize=8)
            inset.tick_params(labelsize=7)
            inset.grid(alpha=0.3)
            ax.grid(alpha=0.3)
            if row == 0:
                ax.legend(loc="best", fontsize=8)
            s = spectra.get(t["channel"])
            ax2 = axes[row][1]
            if s:
                ax2.semilogy(s["freq_hz"], [max(x, 1e-12) for x in s["before"]], color="tab:red", ls="--",
                             label="residual before")
                ax2.semilogy(s["freq_hz"], [max(x, 1e-12) for x in s["after"]], color="tab:blue",
                             label="residual after")
                for lo, hi in ((0.8, 1.5), (2.0, 8.0), (9.0, 13.0)):
                    ax2.axvspan(lo, hi, color="0.9")
                ax2.set_xlim(0, 20)
                ax2.grid(alpha=0.3)
                if row == 0:
                    ax2.legend(loc="best", fontsize=8)
        axes[-1][0].set_xlabel("time from trigger (s)")
        axes[-1][1].set_xlabel("frequency (Hz); bands: body, shuffle, pitch")
        fig.suptitle(f"held-out {ev['type']} in gear {ev['gear']} at {ev['t_event_s']:.1f} s "
                     f"(misfit {ev['score_before']:.2f} -> {ev['score_after']:.2f}); {title_tail}")
        fig.subplots_adjust(hspace=0.75, left=0.07, right=0.98, top=0.93, bottom=0.12)
        out = f"{a.prefix}_event{ev['event']}.png"
        fig.savefig(out, dpi=90)
        plt.close(fig)
        print(out)


if __name__ == "__main__":
    main()
