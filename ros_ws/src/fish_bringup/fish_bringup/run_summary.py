"""Key figures and plots of a recorded run, from its bag alone (no rclpy).

Kinematics come from /fish/kinematics (fish_msgs/BodyKinematics), pressures from
/fish/lateral_line (fish_msgs/LateralLine, absolute Pa), torques from /fish/torque_cmd, and the
path the controller followed from /fish/reference_path (nav_msgs/Path, the last one recorded).
Times are the messages' header stamps [s] (simulation time).
"""

from __future__ import annotations

import os
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fish_bringup.reader import bag_info, read_messages


def _t(header) -> float:
    return header.stamp.sec + header.stamp.nanosec * 1e-9


@dataclass
class RunData:
    """Arrays of one run: track columns t, x, y, heading, u, v, omega; pressures (n, sensors) [Pa]."""

    counts: Counter = field(default_factory=Counter)
    track: np.ndarray = field(default_factory=lambda: np.zeros((0, 7)))
    torque: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    pressure_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    pressure: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    reference: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))


@dataclass
class RunFigures:
    """Key figures of a run (SI units); speeds over the second half (after the start-up transient)."""

    sim_time: float
    mean_u: float
    path_speed: float
    distance: float
    final_x: float
    final_y: float
    final_heading: float
    torque_rms: float


def load_run(bag: str | os.PathLike, namespace: str = "/fish") -> RunData:
    """Read the run's kinematics, torques, lateral-line pressures and reference path from a bag."""
    data = RunData()
    track, torque, pt, pressure = [], [], [], []
    kin, cmd, ll = f"{namespace}/kinematics", f"{namespace}/torque_cmd", f"{namespace}/lateral_line"
    ref = f"{namespace}/reference_path"
    data.counts = Counter({name: t.count for name, t in bag_info(bag).topics.items()})
    for m in read_messages(bag, topics=[kin, cmd, ll, ref]):
        k = m.message
        if m.topic == ref:
            data.reference = np.array([(p.pose.position.x, p.pose.position.y) for p in k.poses]).reshape(-1, 2)
        elif m.topic == kin:
            track.append((_t(k.header), k.x, k.y, k.heading, k.u, k.v, k.omega))
        elif m.topic == cmd:
            torque.append((_t(k.header), k.torque))
        elif m.topic == ll and len(k.pressure):
            pt.append(_t(k.header))
            pressure.append(list(k.pressure))
    if track:
        data.track = np.array(track)
    if torque:
        data.torque = np.array(torque)
    if pressure and len({len(p) for p in pressure}) == 1:
        data.pressure_t, data.pressure = np.array(pt), np.array(pressure)
    return data


def figures(run: RunData) -> RunFigures:
    """Mean forward speed, mean path speed and distance over the second half of the run."""
    tr = run.track
    if len(tr) < 2:
        raise ValueError("the run has fewer than two kinematics messages")
    t = tr[:, 0]
    half = t >= t[0] + 0.5 * (t[-1] - t[0])
    first = np.flatnonzero(half)[0]
    steps = np.hypot(np.diff(tr[:, 1]), np.diff(tr[:, 2]))
    dist_half = float(np.hypot(*(tr[-1, 1:3] - tr[first, 1:3])))
    span = t[-1] - t[first]
    tau = run.torque[:, 1] if len(run.torque) else np.zeros(1)
    return RunFigures(
        sim_time=float(t[-1]),
        mean_u=float(tr[half, 4].mean()),
        path_speed=dist_half / span if span > 0 else 0.0,
        distance=float(steps.sum()),
        final_x=float(tr[-1, 1]),
        final_y=float(tr[-1, 2]),
        final_heading=float(tr[-1, 3]),
        torque_rms=float(np.sqrt(np.mean(tau**2))),
    )


def trajectory_figure(run: RunData):
    """The figure of plot_trajectory: the track over the reference path (odom frame), and (u, omega)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t, x, y, _, u, _, omega = run.track.T
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(11, 4.5))
    if len(run.reference):
        # Only the part of the path near the track: a long path would shrink the track to a dot.
        ref = run.reference
        pad = 0.1 * max(np.ptp(x), np.ptp(y), 1e-9)
        near = (ref[:, 0] >= x.min() - pad) & (ref[:, 0] <= x.max() + pad)
        shown = ref[near] if near.sum() >= 2 else ref
        ax0.plot(shown[:, 0], shown[:, 1], "--", color="tab:orange", lw=1.2, label="reference path")
    ax0.plot(x, y, "k-", lw=1.2, label="body")
    ax0.plot(x[0], y[0], "go", label="start")
    ax0.plot(x[-1], y[-1], "rs", label="end")
    ax0.set(xlabel="x [m]", ylabel="y [m]", title=f"Trajectory (odom frame), {t[-1]:.0f} s")
    ax0.axis("equal")
    ax0.legend()
    ax1.plot(u, omega, "b-", lw=0.8)
    ax1.set(xlabel="u [m/s]", ylabel="ω [rad/s]", title="Reduced velocity space")
    fig.tight_layout()
    return fig


def plot_trajectory(run: RunData, path: Path) -> Path:
    """PNG of the trajectory over the reference path in the odom frame and of the reduced velocities."""
    import matplotlib.pyplot as plt

    fig = trajectory_figure(run)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_lateral_line(run: RunData, path: Path) -> Path:
    """PNG of each lateral-line sensor's pressure relative to its mean [Pa] over time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    p = run.pressure
    fig, ax = plt.subplots(figsize=(11, 4.5))
    for i in range(p.shape[1]):
        ax.plot(run.pressure_t, p[:, i] - p[:, i].mean(), lw=0.8, label=f"sensor {i}")
    ax.set(xlabel="t [s]", ylabel="p - mean(p) [Pa]", title="Lateral-line pressures (absolute Pa, mean removed)")
    ax.legend(ncol=5, fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
