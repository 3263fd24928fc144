"""Measures of a swimmer trajectory under periodic torque: limit cycle, figure-8, straight mean path."""

from __future__ import annotations

import numpy as np


def _dominant_frequency(t, x):
    x = x - x.mean()
    dt = t[1] - t[0]
    f = np.fft.rfftfreq(len(x), dt)
    a = np.abs(np.fft.rfft(x * np.hanning(len(x))))
    return float(f[np.argmax(a[1:]) + 1])


def limit_cycle_measures(t, theta, u, omega, x, y, period: float = 2 * np.pi, periods: int = 3) -> dict:
    """Measures over the last ``periods`` torque periods of a trajectory sampled at a fixed step.

    cycle_mismatch: rms difference of (u, omega) between the last two periods over their rms spread;
    u_freq_ratio / omega_freq_ratio: dominant frequencies of u and omega over the torque frequency
    (2 and 1 for a figure-8); heading_drift_deg: change of the period-mean heading between the last two
    periods; path_straightness: net displacement over path of the period means (1 for a straight line);
    u_mean, omega_amplitude in the trajectory's units.
    """
    dt = t[1] - t[0]
    n = int(round(period / dt))
    m = slice(len(t) - periods * n, len(t))
    a = np.column_stack([u, omega])
    last, prev = a[-n:], a[-2 * n:-n]
    spread = np.sqrt(((last - last.mean(axis=0)) ** 2).sum(axis=1).mean())
    mismatch = np.sqrt(((last - prev) ** 2).sum(axis=1).mean()) / spread
    fr = 1.0 / period
    hd = np.degrees(abs(theta[-n:].mean() - theta[-2 * n:-n].mean()))
    mx = np.array([x[len(t) - (k + 1) * n: len(t) - k * n].mean() for k in range(periods)])[::-1]
    my = np.array([y[len(t) - (k + 1) * n: len(t) - k * n].mean() for k in range(periods)])[::-1]
    seg = np.hypot(np.diff(mx), np.diff(my))
    straight = np.hypot(mx[-1] - mx[0], my[-1] - my[0]) / max(seg.sum(), 1e-300)
    return {
        "cycle_mismatch": float(mismatch),
        "u_freq_ratio": _dominant_frequency(t[m], u[m]) / fr,
        "omega_freq_ratio": _dominant_frequency(t[m], omega[m]) / fr,
        "heading_drift_deg": float(hd),
        "path_straightness": float(straight),
        "u_mean": float(u[m].mean()),
        "omega_amplitude": float(0.5 * (omega[m].max() - omega[m].min())),
    }
