"""Speed of the panel-method swimmer: 100 s from rest under tau = sin t, default resolution, one thread.

Prints the CPU cost of a step against the number of wake blobs (about 1 ms fixed plus a part growing
as the square of the blob count, from the blob-blob and blob-panel sums) and, as its last line, a JSON
object with realtime_factor (simulated seconds per wall second), panels, max_vortices and dt, plus the
CPU-time realtime factor and the machine's load average (the wall figure suffers on a shared machine).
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
    """Step the swimmer to t_end; wall and CPU seconds, blob counts and CPU cost of every step."""
    sim = make_swimmer(params)
    nv, cost = [], []
    t0, c0 = time.perf_counter(), time.process_time()
    n = int(round(t_end / params.dt))
    for _ in range(n):
        a = time.process_time()
        sim.step(params.dt, torque=np.sin)
        cost.append(time.process_time() - a)
        nv.append(len(sim.flow.wake))
    return time.perf_counter() - t0, time.process_time() - c0, np.array(nv), np.array(cost), sim


def main():
    p = SwimmerParams()
    t_end = 100.0
    wall, cpu, nv, cost, sim = run(p, t_end)
    rtf = t_end / wall
    # cost of a step against the number of blobs: bins of the main run, then capped runs with larger wakes
    bins = {}
    for lo in range(0, p.max_vortices + 1, max(1, p.max_vortices // 4)):
        m = (nv >= lo) & (nv < lo + max(1, p.max_vortices // 4))
        if m.any():
            bins[int(np.median(nv[m]))] = float(np.median(cost[m]) * 1e3)
    for cap in (2 * p.max_vortices, 4 * p.max_vortices):
        q = SwimmerParams(max_vortices=cap)
        _, _, nv2, c2, _ = run(q, cap * q.dt + 10.0)
        m = nv2 == nv2.max()
        bins[int(nv2.max())] = float(np.median(c2[m]) * 1e3)
    ks = sorted(bins)
    print("CPU cost of a step (ms) against the number of wake blobs:")
    for k in ks:
        print(f"  {k:5d} blobs: {bins[k]:7.3f} ms")
    x = np.array(ks[1:], float)
    y = np.array([bins[k] for k in ks[1:]])
    slope = np.polyfit(np.log(x), np.log(y - min(bins[ks[0]], 0.9 * y.min())), 1)[0] if len(x) > 2 else float("nan")
    state = sim.states()[0]
    print(f"100 s simulated in {wall:.2f} s wall ({cpu:.2f} s CPU): realtime factor {rtf:.1f} "
          f"(CPU {t_end / cpu:.1f}); final u = {state.velocity[0]:.3f} m/s; load average {os.getloadavg()[0]:.1f}")
    print(json.dumps({
        "realtime_factor": round(rtf, 2),
        "panels": sim.bodies[0].outline.n_panels,
        "max_vortices": p.max_vortices,
        "dt": p.dt,
        "wall_s": round(wall, 3),
        "cpu_realtime_factor": round(t_end / cpu, 2),
        "load_average": round(os.getloadavg()[0], 2),
        "step_ms_by_vortices": {str(k): round(v, 3) for k, v in bins.items()},
        "cost_growth_exponent": round(float(slope), 2),
    }))


if __name__ == "__main__":
    main()
