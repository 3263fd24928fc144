"""Speed of the panel-method swimmer: 100 s from rest under tau = sin t, default resolution, one thread.

Prints the step cost against the number of wake vortices and, as its last line, a JSON object with
realtime_factor (simulated seconds per wall second), panels, max_vortices and dt.
Run: OMP_NUM_THREADS=1 .venv/bin/python bench/sim_speed.py
"""

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "ros_ws" / "src" / "fish_sim"))

from fish_sim.physics.panel.swimmer import SwimmerParams, make_swimmer  # noqa: E402


def run(params: SwimmerParams, t_end: float):
    sim = make_swimmer(params)
    nv, cost = [], []
    t0 = time.perf_counter()
    n = int(round(t_end / params.dt))
    for _ in range(n):
        a = time.perf_counter()
        sim.step(params.dt, torque=np.sin)
        cost.append(time.perf_counter() - a)
        nv.append(len(sim.flow.wake))
    return time.perf_counter() - t0, np.array(nv), np.array(cost), sim


def main():
    p = SwimmerParams()
    t_end = 100.0
    wall, nv, cost, sim = run(p, t_end)
    rtf = t_end / wall
    # cost of a step against the number of blobs: bins of the main run, then capped runs with larger wakes
    bins = {}
    for lo in range(0, p.max_vortices + 1, max(1, p.max_vortices // 4)):
        m = (nv >= lo) & (nv < lo + max(1, p.max_vortices // 4))
        if m.any():
            bins[int(np.median(nv[m]))] = float(np.median(cost[m]) * 1e3)
    for cap in (2 * p.max_vortices, 4 * p.max_vortices):
        q = SwimmerParams(max_vortices=cap)
        _, nv2, c2, _ = run(q, cap * q.dt + 10.0)
        m = nv2 == nv2.max()
        bins[int(nv2.max())] = float(np.median(c2[m]) * 1e3)
    ks = sorted(bins)
    print("step cost (ms) against wake blobs:")
    for k in ks:
        print(f"  {k:5d} blobs: {bins[k]:7.3f} ms")
    x = np.array(ks[1:], float)
    y = np.array([bins[k] for k in ks[1:]])
    slope = np.polyfit(np.log(x), np.log(y - min(bins[ks[0]], 0.9 * y.min())), 1)[0] if len(x) > 2 else float("nan")
    state = sim.states()[0]
    print(f"100 s simulated in {wall:.2f} s wall: realtime factor {rtf:.1f}; final u = {state.velocity[0]:.3f} m/s")
    print(json.dumps({
        "realtime_factor": round(rtf, 2),
        "panels": sim.bodies[0].outline.n_panels,
        "max_vortices": p.max_vortices,
        "dt": p.dt,
        "wall_s": round(wall, 3),
        "step_ms_by_vortices": {str(k): round(v, 3) for k, v in bins.items()},
        "cost_growth_exponent": round(float(slope), 2),
    }))


if __name__ == "__main__":
    main()
