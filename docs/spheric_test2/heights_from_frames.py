#!/usr/bin/env python3
"""H1-H4 of a spheric_test2_3d run from its particle files, by the gauges' column rule.

    python docs/spheric_test2/heights_from_frames.py OUT_DIR [L0] [--plot FILE.png]

For runs whose gauges.csv predates the gauges' present rule (or to check it): at each frame of
OUT_DIR/particles.pvd, the fluid particles within L0 (default 0.035 m) of each gauge's line; the
top of the column from the lowest of them to the first gap above 2 L0, plus L0/2, and 0 where
there are none or where the lowest is more than 2 L0 above the floor's wall particles (at
y = -L0/2: every gauge stands over the floor), that is water falling through the air. Prints
time and each gauge's height beside MARIN's (marin_heights.csv beside this script, linearly
interpolated), and the RMS difference of each over the frames that file covers. --plot draws
the four heights against MARIN's and P1 (OUT_DIR/probes.csv, per step and over 5 ms) against
MARIN's (marin_pressure.csv). Needs pyvista and matplotlib (the tests' venv has both:
target/venv/bin/python).
"""

import csv
import math
import os
import sys

import numpy as np
import pyvista as pv

# The gauges' lines (x, z), m, as in cases/spheric_test2_3d.toml.
LINES = {"H1": (2.724, 0.5), "H2": (2.228, 0.5), "H3": (1.732, 0.5), "H4": (0.582, 0.5)}


def column(ys, l0):
    if len(ys) == 0:
        return 0.0
    ys = np.sort(ys)
    if ys[0] - (-0.5 * l0) > 2.0 * l0:
        return 0.0
    top = ys[0]
    for y in ys[1:]:
        if y - top > 2.0 * l0:
            break
        top = y
    return top + 0.5 * l0


def plot(out, te, exp, frames, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    end = frames["t"][-1]
    fig, axes = plt.subplots(5, 1, figsize=(7, 11), sharex=True)
    shown = te <= end + 0.05
    for ax, g in zip(axes, LINES):
        ax.plot(te[shown], exp[g][shown], "k-", lw=1, label="MARIN")
        ax.plot(frames["t"], frames[g], "o-", color="C0", ms=3, lw=1, label="mps (particle files)")
        ax.set_ylabel(f"{g} (m)")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper left")
    with open(os.path.join(out, "probes.csv")) as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    t = np.array([float(r["time"]) for r in rows])
    p1 = np.array([float(r["P1"]) for r in rows]) / 1e3
    # 5 ms running mean: MPS pressures jump from step to step.
    k = max(int(round(0.0025 / np.median(np.diff(t)))), 1)
    mean = np.convolve(p1, np.ones(2 * k + 1) / (2 * k + 1), mode="same")
    axes[4].plot(t, p1, color="0.7", lw=0.5, label="per step")
    axes[4].plot(t, mean, "C0-", lw=1, label="5 ms mean")
    with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "marin_pressure.csv")) as f:
        marin = list(csv.DictReader(line for line in f if not line.startswith("#")))
    tm = np.array([float(r["time"]) for r in marin])
    pm = np.array([float(r["P1"]) for r in marin]) / 1e3
    axes[4].plot(tm[tm <= end + 0.05], pm[tm <= end + 0.05], "k-", lw=1, label="MARIN")
    axes[4].set_ylabel("P1 (kPa)")
    axes[4].set_xlabel("t (s)")
    axes[4].legend(loc="upper right")
    axes[4].grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    print(f"wrote {path}")


def main(out, l0, plot_to=None):
    here = os.path.dirname(os.path.abspath(__file__))
    with open(os.path.join(here, "marin_heights.csv")) as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    te = np.array([float(r["time"]) for r in rows])
    exp = {g: np.array([float(r[g]) for r in rows]) for g in LINES}
    reader = pv.get_reader(os.path.join(out, "particles.pvd"))
    sq = {g: [] for g in LINES}
    frames = {"t": [], **{g: [] for g in LINES}}
    print("t " + " ".join(f"{g} {g}_MARIN" for g in LINES))
    for t in reader.time_values:
        reader.set_active_time_value(t)
        m = reader.read()[0]
        p = np.asarray(m.points)
        fluid = np.asarray(m["particle_type"]) == 0
        line = f"{t:.3f}"
        frames["t"].append(t)
        for g, (x, z) in LINES.items():
            near = fluid & ((p[:, 0] - x) ** 2 + (p[:, 2] - z) ** 2 <= l0 * l0)
            h = column(p[near, 1], l0)
            frames[g].append(h)
            e = float(np.interp(t, te, exp[g]))
            sq[g].append((h - e) ** 2)
            line += f" {h:.4f} {e:.4f}"
        print(line)
    for g in LINES:
        print(f"{g} RMS difference over {len(sq[g])} frames: {math.sqrt(sum(sq[g]) / len(sq[g])):.4f} m")
    if plot_to:
        plot(out, te, exp, frames, plot_to)


if __name__ == "__main__":
    args = sys.argv[1:]
    plot_to = None
    if "--plot" in args:
        k = args.index("--plot")
        if k + 1 >= len(args):
            sys.exit(__doc__)
        plot_to = args[k + 1]
        del args[k : k + 2]
    if len(args) not in (1, 2):
        sys.exit(__doc__)
    main(args[0], float(args[1]) if len(args) == 2 else 0.035, plot_to)
