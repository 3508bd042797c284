#!/usr/bin/env python3
"""SPHERIC test 2: a run of cases/spheric_test2_3d.toml against MARIN's water heights, and P1.

    python3 docs/spheric_test2/compare.py OUT_DIR

Reads OUT_DIR/gauges.csv and OUT_DIR/probes.csv (one row per step) and marin_heights.csv beside
this script. For each gauge H1-H4, prints the RMS difference (the run's value at each 0.01 s of
the experiment's series, linearly interpolated between steps, over the times both cover), the
same from the wave's arrival at that gauge (the experiment's first height above 5 mm), and the
arrival times of both. Then P1 against MARIN's (marin_pressure.csv): the arrival (the first
time the pressure passes 500 Pa), the first peak (the largest value in the 0.1 s after the
arrival, raw and averaged over 5 ms), and the mean and RMS difference after it.

Standard library only. heights_from_frames.py beside it draws the heights and P1.
"""

import csv
import math
import os
import sys

GAUGES = ("H1", "H2", "H3", "H4")
# A gauge counts the wave as arrived when the water passes this height, m (the experiment's
# gauges read up to 0.9 mm at rest; 5 mm is well clear of that and of one MPS particle layer's
# noise at the gauge).
ARRIVAL = 0.005


def columns(path):
    with open(path) as f:
        rows = [r for r in csv.reader(line for line in f if not line.startswith("#"))]
    head, body = rows[0], rows[1:]
    return {name: [float(r[k]) for r in body] for k, name in enumerate(head)}


def at(ts, ys, t):
    """ys at t, linear between the samples (ts increasing)."""
    lo, hi = 0, len(ts) - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if ts[mid] <= t:
            lo = mid
        else:
            hi = mid
    if ts[hi] == ts[lo]:
        return ys[lo]
    w = (t - ts[lo]) / (ts[hi] - ts[lo])
    return (1 - w) * ys[lo] + w * ys[hi]


def rms(values):
    return math.sqrt(sum(v * v for v in values) / len(values)) if values else float("nan")


def arrival(ts, hs, rising):
    """The first time the height passes ARRIVAL (rising) or drops below its start by it."""
    h0 = hs[0]
    for t, h in zip(ts, hs):
        if (rising and h > ARRIVAL) or (not rising and h < h0 - ARRIVAL):
            return t
    return None


def heights(exp, g, end):
    print(f"run to t = {end:.3f} s")
    print("| gauge | compared | RMS (m) | RMS from arrival (m) | arrival: run / MARIN (s) |")
    print("| --- | --- | --- | --- | --- |")
    for name in GAUGES:
        if name not in g:
            continue
        pairs = [(t, h) for t, h in zip(exp["time"], exp[name]) if t <= end]
        diff = [(t, at(g["time"], g[name], t) - h) for t, h in pairs]
        # H4 stands in the reservoir: its wave is the level's fall.
        rising = name != "H4"
        te = arrival(exp["time"], exp[name], rising)
        tr = arrival(g["time"], g[name], rising)
        late = [d for t, d in diff if te is not None and t >= te]
        fmt = lambda t: "-" if t is None else f"{t:.3f}"
        print(f"| {name} | {len(pairs)} times, 0-{pairs[-1][0]:.2f} s | {rms([d for _, d in diff]):.4f} "
              f"| {rms(late):.4f} | {fmt(tr)} / {fmt(te)} |")


def first_peak(ts, ps):
    """P1's arrival (the first time it passes 500 Pa) and its largest value in the 0.1 s after,
    raw and as a 5 ms running mean (MPS pressures jump from step to step; the experiment's
    sensor reads about every 1 ms there): (arrival, (t, raw peak), (t, 5 ms peak)), or None."""
    first = next((t for t, x in zip(ts, ps) if x > 500.0), None)
    if first is None:
        return None
    window = [(t, x) for t, x in zip(ts, ps) if first <= t <= first + 0.1]
    wt, wp = [t for t, _ in window], [x for _, x in window]
    smooth = [(t, running_mean(wt, wp, t, 0.0025)) for t in wt]
    return first, max(window, key=lambda tx: tx[1]), max(smooth, key=lambda tx: tx[1])


def running_mean(ts, ps, t, half):
    """The mean of the samples within `half` of t (NaN where there are none)."""
    near = [x for s, x in zip(ts, ps) if abs(s - t) <= half]
    return sum(near) / len(near) if near else float("nan")


def p1(p, marin, end):
    run = first_peak(p["time"], p["P1"])
    exp = first_peak(marin["time"], marin["P1"])
    if run is None:
        print("P1: no pressure above 500 Pa")
        return
    print("| P1 | run | MARIN |")
    print("| --- | --- | --- |")
    print(f"| arrival (> 500 Pa), s | {run[0]:.4f} | {exp[0]:.4f} |")
    print(f"| first peak, raw | {run[1][1]:.0f} Pa at {run[1][0]:.4f} s "
          f"| {exp[1][1]:.0f} Pa at {exp[1][0]:.4f} s |")
    print(f"| first peak, 5 ms mean | {run[2][1]:.0f} Pa at {run[2][0]:.4f} s "
          f"| {exp[2][1]:.0f} Pa at {exp[2][0]:.4f} s |")
    # After the impact, the experiment's samples every 10 ms against the run's 10 ms mean there.
    # The file is denser up to 0.6 s (every 1 ms): thin it to one sample in 10 ms throughout.
    later = []
    for t, x in zip(marin["time"], marin["P1"]):
        if exp[0] + 0.1 < t <= end - 0.005 and (not later or t - later[-1][0] >= 0.0095):
            later.append((t, x))
    if later:
        run_at = [running_mean(p["time"], p["P1"], t, 0.005) for t, _ in later]
        diff = [r - x for r, (_, x) in zip(run_at, later)]
        mean_run = sum(run_at) / len(run_at)
        mean_exp = sum(x for _, x in later) / len(later)
        print(f"| mean from the peak's end ({later[0][0]:.2f}-{later[-1][0]:.2f} s), Pa "
              f"| {mean_run:.0f} | {mean_exp:.0f} |")
        print(f"RMS difference of the run's 10 ms mean there: {rms(diff):.0f} Pa "
              f"({len(later)} times)")


def main(argv):
    if len(argv) != 2:
        sys.exit(__doc__)
    out = argv[1]
    here = os.path.dirname(os.path.abspath(__file__))
    exp = columns(os.path.join(here, "marin_heights.csv"))
    g = columns(os.path.join(out, "gauges.csv"))
    p = columns(os.path.join(out, "probes.csv"))
    marin = columns(os.path.join(here, "marin_pressure.csv"))
    end = g["time"][-1]
    heights(exp, g, end)
    p1(p, marin, end)


if __name__ == "__main__":
    main(sys.argv)
