"""The swimmer's (u, omega) limit cycle and serpentine path (Fig. 2.2b) from rest under tau = sin t.

Writes out/figures/swimmer_limit_cycle.png and out/figures/swimmer_path.png and prints, as its last line,
a JSON object with the figure paths and the limit-cycle measures.
Run: .venv/bin/python bench/swimmer_figures.py [t_end]
"""

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import json  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "ros_ws" / "src" / "fish_sim"))

from fish_sim.physics.panel.swim_analysis import limit_cycle_measures  # noqa: E402
from fish_sim.physics.panel.swimmer import SwimmerParams, make_swimmer  # noqa: E402


def main():
    t_end = float(sys.argv[1]) if len(sys.argv) > 1 else 100.0
    p = SwimmerParams()
    sim = make_swimmer(p)
    rows = []
    while sim.time < t_end - 1e-9:
        sim.step(p.dt, torque=np.sin)
        s = sim.states()[0]
        rows.append([sim.time, *s.pose, *s.velocity])
    r = np.array(rows)
    t, x, y, th, u, v, w = r.T
    meas = limit_cycle_measures(t, th, u, w, x, y)
    out = ROOT / "out" / "figures"
    out.mkdir(parents=True, exist_ok=True)
    bl = p.chord
    fig, ax = plt.subplots(figsize=(5, 4.5))
    late = t > t_end - 4 * np.pi
    ax.plot(u / bl, w, color="0.75", lw=0.8, label="from rest")
    ax.plot(u[late] / bl, w[late], color="C0", lw=2, label="last two periods")
    ax.set_xlabel("u [BL/s]")
    ax.set_ylabel(r"$\omega$ [rad/s]")
    ax.set_title(r"swimmer, $\tau = \sin t$: limit cycle in $(u, \omega)$")
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    f1 = out / "swimmer_limit_cycle.png"
    fig.savefig(f1, dpi=120)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6, 5))
    ax.plot(x / bl, y / bl, "k", lw=1, label="path of the centroid")
    # period-averaged path
    T = 2 * np.pi
    k = np.floor(t / T).astype(int)
    mx = [x[k == i].mean() / bl for i in np.unique(k) if np.sum(k == i) > 10]
    my = [y[k == i].mean() / bl for i in np.unique(k) if np.sum(k == i) > 10]
    ax.plot(mx, my, "o-", color="C3", ms=3, lw=1, label="mean over each period")
    pos, gam = sim.wake()
    ax.scatter(pos[:, 0] / bl, pos[:, 1] / bl, c=np.sign(gam), cmap="bwr", s=4, alpha=0.6, label="wake blobs")
    ol = sim.outlines()[0]
    ax.fill(ol[:, 0] / bl, ol[:, 1] / bl, color="0.3")
    ax.set_aspect("equal")
    ax.set_xlabel("x [BL]")
    ax.set_ylabel("y [BL]")
    ax.set_title("serpentine path, straight on average")
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    f2 = out / "swimmer_path.png"
    fig.savefig(f2, dpi=120)
    plt.close(fig)
    print(json.dumps({"limit_cycle_png": str(f1.relative_to(ROOT)), "path_png": str(f2.relative_to(ROOT)),
                      **{k: round(float(v), 4) for k, v in meas.items()}}))


if __name__ == "__main__":
    main()
