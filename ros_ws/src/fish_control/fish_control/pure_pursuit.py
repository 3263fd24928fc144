"""Pure pursuit guidance (§2.5): target heading, heading error and target speed from a path.

The target index i starts at 0; at every update, while the pursuer is within the sight horizon d
of point i, i advances (it never goes back). The pursuit vector r_i gives theta_target in the
fixed frame and theta_e = theta_target - theta, wrapped to (-pi, pi]. The dissertation takes
d = 10 body lengths. Progress and the signed cross-track error are measured to the closest path
segment, searched forward from the last one so that a closed path (a circle) is not short-cut.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fish_control.paths import RefPath


def wrap_angle(a):
    """Angle(s) wrapped to (-pi, pi] [rad]."""
    w = np.mod(np.asarray(a, dtype=float) + np.pi, 2.0 * np.pi) - np.pi
    w = np.where(w == -np.pi, np.pi, w)
    return float(w) if np.ndim(w) == 0 else w


@dataclass(frozen=True)
class PursuitResult:
    """One pure-pursuit update, the fields of fish_msgs/PursuitTarget (lengths in the path's units)."""

    target_heading: float
    heading_error: float
    target_speed: float
    target_point: tuple[float, float]
    target_index: int
    progress: float
    cross_track_error: float
    path_complete: bool


class PurePursuit:
    """Pure pursuit of a RefPath with sight horizon ``sight_horizon`` (same length unit as the path)."""

    def __init__(self, path: RefPath, sight_horizon: float):
        if not (math.isfinite(sight_horizon) and sight_horizon > 0.0):
            raise ValueError(f"sight_horizon must be positive and finite, got {sight_horizon!r}")
        self.path = path
        self.d = float(sight_horizon)
        self._arc = path.arc_length
        self._seg = np.diff(path.points, axis=0)
        self._seg_len = np.linalg.norm(self._seg, axis=1)
        self.reset()

    def reset(self) -> None:
        self.index = 0
        self._closest = 0

    def update(self, x: float, y: float, heading: float) -> PursuitResult:
        """Advance the target for the pursuer at (x, y) with heading [rad].

        ValueError if the pose is not finite, or so far out (near the float limit) that a distance
        overflows: the result would carry inf or NaN, and the state (target index) is left as it was.
        """
        if not all(math.isfinite(v) for v in (x, y, heading)):
            raise ValueError(f"pursuer pose must be finite, got x={x!r}, y={y!r}, heading={heading!r}")
        pts = self.path.points
        pos = np.array((x, y))
        n = len(pts)
        index, closest = self.index, self._closest
        # Overflow is detected below, from the results; numpy need not warn about it as well.
        with np.errstate(over="ignore", invalid="ignore"):
            while self.index < n - 1 and float(np.hypot(*(pts[self.index] - pos))) < self.d:
                self.index += 1
            r = pts[self.index] - pos
            distance = float(np.hypot(*r))
            target_heading = math.atan2(r[1], r[0])
            k, progress, cte = self._closest_point(pos)
        if not all(math.isfinite(v) for v in (distance, target_heading, progress, cte)):
            self.index, self._closest = index, closest
            raise ValueError(f"pursuer pose x={x!r}, y={y!r} is too far out: its distances to the path overflow")
        complete = self.index == n - 1 and distance < self.d
        return PursuitResult(
            target_heading=target_heading,
            heading_error=wrap_angle(target_heading - heading),
            target_speed=float(self.path.speeds[k]),
            target_point=(float(pts[self.index, 0]), float(pts[self.index, 1])),
            target_index=int(self.index),
            progress=progress,
            cross_track_error=cte,
            path_complete=bool(complete),
        )

    def _closest_point(self, pos: np.ndarray) -> tuple[int, float, float]:
        """Closest segment between the last closest one and the target: (segment, arc length, signed distance)."""
        lo = self._closest
        hi = max(lo, min(self.index, len(self._seg) - 1)) + 1
        a = self.path.points[lo:hi]
        seg = self._seg[lo:hi]
        seg_len = np.maximum(self._seg_len[lo:hi], 1e-150)
        # Unit directions and hypot, not squared lengths: a pose far out (1e300 m) stays finite.
        unit = seg / seg_len[:, None]
        rel = pos - a
        t = np.clip(np.einsum("ij,ij->i", rel, unit) / seg_len, 0.0, 1.0)
        foot = a + t[:, None] * seg
        dist = np.hypot(pos[0] - foot[:, 0], pos[1] - foot[:, 1])
        j = int(np.argmin(dist))
        k = lo + j
        self._closest = k
        cross = unit[j, 0] * rel[j, 1] - unit[j, 1] * rel[j, 0]
        sign = 1.0 if cross >= 0.0 else -1.0
        progress = float(self._arc[k] + t[j] * self._seg_len[k])
        return k, progress, sign * float(dist[j])
