"""Offline path tracking (Fig. 2.9): pure pursuit + the torque policy on a plant, scored.

Each control period (0.1 s), in the order the ROS graph runs it: the plant's state -> pure
pursuit (theta_target, u_t) -> the policy's torque -> one period of the plant. The run ends when
the end of the path is within the sight horizon, or at max_time. Scores: the mean and maximum of
|cross-track error| in body lengths and the mean |u - u_t| [BL/s].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fish_control.paths import RefPath
from fish_control.policy import TorquePolicy
from fish_control.pure_pursuit import PurePursuit


@dataclass(frozen=True)
class TrackResult:
    t: np.ndarray  # [s]
    xy: np.ndarray  # (n, 2) [BL]
    cross_track: np.ndarray  # signed [BL]
    u: np.ndarray  # [BL/s]
    u_t: np.ndarray  # [BL/s]
    torque: np.ndarray
    completed: bool

    @property
    def scores(self) -> dict[str, float]:
        return {
            "cross_track_mean_bl": float(np.mean(np.abs(self.cross_track))),
            "cross_track_max_bl": float(np.max(np.abs(self.cross_track))),
            "speed_err_mean": float(np.mean(np.abs(self.u - self.u_t))),
            "completed": bool(self.completed),
            "duration_s": float(self.t[-1]),
        }


def track(
    env, policy: TorquePolicy, path: RefPath, sight_horizon_bl: float = 10.0, max_time: float | None = None
) -> TrackResult:
    """Track `path` (in BL) with env (a fish_control.envs plant of batch 1, states in BL)."""
    pp = PurePursuit(path, sight_horizon_bl)
    if max_time is None:
        max_time = 3.0 * path.length / max(float(np.min(path.speeds[path.speeds > 0])), 0.1)
    state = env.reset()
    rows = []
    completed = False
    t = 0.0
    while t <= max_time:
        x, y, heading, u, omega = state[0]
        r = pp.update(x, y, heading)
        if r.path_complete:
            completed = True
            break
        # The policy sees body lengths already: body_length 1 here.
        d = policy.decide(u, omega, heading, r.target_heading, r.target_speed)
        rows.append((t, x, y, r.cross_track_error, u, r.target_speed, d.torque))
        state = env.step(np.array([d.torque]))
        t += env.dt
    a = np.asarray(rows)
    return TrackResult(a[:, 0], a[:, 1:3], a[:, 3], a[:, 4], a[:, 5], a[:, 6], completed)
