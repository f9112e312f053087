#!/usr/bin/python3
"""vm_daemon_check.py ROM_LOG ROM_JSON TRUTH_JSON DAEMON_LOG REQUIRED

What a controller received in `vm: daemon` (candump's ROM_LOG and the JSON `driveline rom decode`
made of it) against the recording's twin truth and the daemon's own log. REQUIRED names the
figures that must have been published, e.g. "ti,to,lash"; any other published figure is checked
too. Tolerances: shuffle frequency 2 % (issue 9's VM test), lash 10 % (the analyzer's 2WD lash
target).

Lost frames: none (the alive counters run without a gap), not even the first one sent after
vcan0 came back (the in-VM script marks that moment with a frame of id MARKER_ID, which candump
captures between the ROM frames): the kernel leaves ENETDOWN pending on the publisher's socket
during the outage, and CanLink::send clears it and sends again. Prints one line per check; exits 1
on any failure."""
import json
import re
import sys

FREQ_TOL = 0.02
LASH_TOL = 0.10

MARKER_ID = 0x6D7
ROM_IDS = range(0x6D0, 0x6D5)

rom_log_path, rom_path, truth_path, log_path, required = sys.argv[1:6]
rom = json.load(open(rom_path))
truth = json.load(open(truth_path))
log = open(log_path).read()
need = set(filter(None, required.split(",")))
failures = []


def check(ok, text):
    print(("ok   " if ok else "FAIL ") + text)
    if not ok:
        failures.append(text)




def counter_losses(path):
    """Per ROM id: (frames lost, of which right after the link came back). The alive counter is
    bits 8..11 (byte 1, low nibble) and runs 0..14 (AUTOSAR E2E profile 1)."""
    last, lost, explained, after_marker = {}, {}, {}, set()
    for line in open(path):
        fields = line.split()
        if len(fields) < 3:
            continue
        frame_id, _, data = fields[2].partition("#")
        frame_id = int(frame_id, 16)
        if frame_id == MARKER_ID:
            after_marker = set(ROM_IDS)
            continue
        if frame_id not in ROM_IDS or len(data) < 4:
            continue
        counter = int(data[2:4], 16) & 0x0F
        if frame_id in last:
            missing = (counter - last[frame_id] - 1) % 15 if counter != last[frame_id] else 0  # a repeat
            lost[frame_id] = lost.get(frame_id, 0) + missing
            if frame_id in after_marker and missing == 1:
                explained[frame_id] = explained.get(frame_id, 0) + 1
        after_marker.discard(frame_id)
        last[frame_id] = counter
    return lost, explained


lost, explained = counter_losses(rom_log_path)
for name, c in rom["messages"].items():
    check(c["crc_errors"] == 0 and c["bad_frames"] == 0,
          f"{name}: {c['frames']} frames, {c['crc_errors']} CRC errors, {c['bad_frames']} bad")
    check(c["sequence_errors"] == 0, f"{name}: {c['sequence_errors']} sequence errors")
    # The publisher clears the ENETDOWN the outage left pending on its socket (CanLink::send): no
    # frame is lost, not even the first after vcan0 came back.
    n, e = lost.get(c["id"], 0), explained.get(c["id"], 0)
    check(n == 0, f"{name}: {n} frames lost, {e} of them the first sent after vcan0 came back")
check(rom["other_frames"] == 1, f"the link-up marker (id 0x{MARKER_ID:X}) captured once: {rom['other_frames']}")

stopped = re.findall(r"stopped after (\d+) frames, (\d+) events", log)
check(len(stopped) == 1, "the daemon logged its stop line once")
if stopped:
    events = int(stopped[0][1])
    check(rom["events_received"] == events,
          f"drivability frames received {rom['events_received']} == events the daemon detected {events}")

for gear, t in truth["gears"].items():
    g = rom["gears"].get(gear)
    check(g is not None, f"gear {gear} in the received table")
    if g is None:
        continue
    for side in ("ti", "to", "ti_open", "to_open"):
        e = g[side]
        published = e["freq_hz"] is not None
        if side in need:
            check(published and e["converged"], f"gear {gear} {side.upper()} published and converged")
        if published:
            want = t[f"{side}_freq_hz"]
            rel = abs(e["freq_hz"] - want) / want
            check(rel <= FREQ_TOL, f"gear {gear} {side.upper()} {e['freq_hz']:.4f} Hz vs truth {want:.4f} Hz: "
                  f"{100 * rel:.2f} % (<= {100 * FREQ_TOL:.0f} %)")
    lash = g["lash"]["lash_deg"]
    if "lash" in need:
        check(lash is not None, f"gear {gear} lash published")
    if lash is not None:
        rel = abs(lash - t["lash_deg"]) / t["lash_deg"]
        check(rel <= LASH_TOL, f"gear {gear} lash {lash:.2f} deg vs truth {t['lash_deg']:.2f} deg: "
              f"{100 * rel:.1f} % (<= {100 * LASH_TOL:.0f} %)")

print(f"{len(failures)} failures")
sys.exit(1 if failures else 0)
