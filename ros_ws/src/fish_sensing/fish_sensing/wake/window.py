"""A sliding window of angular velocities on a uniform sampling grid, fed by irregular samples.

The classifier of §4.3 takes 150 samples at 30 Hz. A robot's drivers may publish at another rate
or drop messages, so incoming samples (t, values) are resampled by linear interpolation onto the
grid t0 + k / rate, where t0 is the first sample's time. A gap longer than ``max_gap`` or a time
that goes backwards (a replayed bag restarting, a simulator reset) restarts the window, since a
window spanning it would not be 5 s of one continuous motion. Non-finite samples are refused.
"""

from __future__ import annotations

import enum
import math
from collections import deque

import numpy as np


class Added(enum.Enum):
    """What add() did with a sample."""

    ACCEPTED = "accepted"
    DUPLICATE = "duplicate"  # same time as the previous sample: ignored
    RESTARTED_GAP = "restarted after a gap"
    RESTARTED_JUMP = "restarted after time went backwards"
    REFUSED_NONFINITE = "refused: non-finite value"
    REFUSED_SHAPE = "refused: wrong number of channels"


class SampleWindow:
    """The last ``length`` grid samples of ``n_channels`` signals at ``rate`` Hz."""

    def __init__(self, n_channels: int, length: int = 150, rate: float = 30.0, max_gap: float = 0.5):
        if n_channels < 1 or length < 2:
            raise ValueError(f"n_channels >= 1 and length >= 2 are required, got {n_channels}, {length}")
        if not (math.isfinite(rate) and rate > 0.0):
            raise ValueError(f"rate must be positive and finite, got {rate}")
        if not (math.isfinite(max_gap) and max_gap >= 1.0 / rate):
            raise ValueError(f"max_gap must be at least one sampling period {1.0 / rate:.4g} s, got {max_gap}")
        self.n_channels, self.length, self.rate, self.max_gap = n_channels, length, rate, max_gap
        self.restarts = 0
        self.clear()

    def clear(self) -> None:
        self._buf: deque[np.ndarray] = deque(maxlen=self.length)
        self._t0 = None  # grid origin [s]
        self._k = 0  # index of the next grid point
        self._last_t = None
        self._last_v = None

    @property
    def full(self) -> bool:
        return len(self._buf) == self.length

    def __len__(self) -> int:
        return len(self._buf)

    @property
    def end_time(self) -> float | None:
        """Time of the newest grid sample [s], or None when empty."""
        if not self._buf:
            return None
        return self._t0 + (self._k - 1) / self.rate

    def window(self) -> np.ndarray:
        """The window (n_channels, length), oldest first; only when full."""
        if not self.full:
            raise ValueError(f"the window has {len(self._buf)} of {self.length} samples")
        return np.stack(self._buf, axis=1)

    def _grid(self, k: int) -> float:
        return self._t0 + k / self.rate

    def add(self, t: float, values) -> Added:
        """Add the sample values (n_channels,) taken at time t [s]; returns what was done."""
        v = np.asarray(values, dtype=float).reshape(-1)
        if v.shape != (self.n_channels,):
            return Added.REFUSED_SHAPE
        if not (math.isfinite(t) and np.all(np.isfinite(v))):
            return Added.REFUSED_NONFINITE
        result = Added.ACCEPTED
        if self._last_t is not None:
            if t == self._last_t:
                return Added.DUPLICATE
            if t < self._last_t:
                result = Added.RESTARTED_JUMP
            elif t - self._last_t > self.max_gap:
                result = Added.RESTARTED_GAP
            if result is not Added.ACCEPTED:
                self.clear()
                self.restarts += 1
        if self._last_t is None:
            self._t0, self._k = t, 0
            self._buf.append(v.copy())
            self._k = 1
        else:
            # Grid points in (last_t, t], interpolated; a tolerance keeps float noise in the
            # stamps from dropping a grid point that coincides with a sample.
            tol = 1e-9 * max(1.0, abs(t))
            while self._grid(self._k) <= t + tol:
                g = self._grid(self._k)
                w = min(1.0, max(0.0, (g - self._last_t) / (t - self._last_t)))
                self._buf.append((1.0 - w) * self._last_v + w * v)
                self._k += 1
        self._last_t, self._last_v = t, v
        return result
