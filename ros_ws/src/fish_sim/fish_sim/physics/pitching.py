"""The pitching law of the upstream foil of the wake tunnel (§4.2, eq. 4.1).

theta_1(t) = A(t) F(t): a square wave of angular position between +A_k and -A_k, each switch a
servo move whose angular rate is limited to ``rate_limit`` (200 deg/s in §4.2) and whose
acceleration is limited to ``accel_limit`` (a real servo's torque limit; it also keeps the
prescribed acceleration finite for the fluid solver). The servo's jitter gives each half cycle
its own amplitude and duration, drawn from a seeded normal distribution around the nominal A
and T/2. Angles in rad, times in s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PitchingLaw:
    """Parameters of eq. 4.1: nominal amplitude [deg] and period [s], servo limits and jitter."""

    amplitude_deg: float
    period: float
    rate_limit_deg_s: float = 200.0
    accel_limit_deg_s2: float = 6000.0
    amplitude_jitter: float = 0.03  # relative standard deviation of each half cycle's amplitude
    period_jitter: float = 0.03  # relative standard deviation of each half cycle's duration
    seed: int = 0

    def __post_init__(self) -> None:
        for name in (
            "amplitude_deg",
            "period",
            "rate_limit_deg_s",
            "accel_limit_deg_s2",
            "amplitude_jitter",
            "period_jitter",
        ):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"pitching law: {name} must be a finite number, got {value!r}")
        if self.amplitude_deg < 0.0 or self.amplitude_deg >= 90.0:
            raise ValueError(f"pitching law: amplitude_deg must be in [0, 90), got {self.amplitude_deg}")
        for name in ("period", "rate_limit_deg_s", "accel_limit_deg_s2"):
            if getattr(self, name) <= 0.0:
                raise ValueError(f"pitching law: {name} must be positive, got {getattr(self, name)}")
        if not (0.0 <= self.amplitude_jitter < 0.3 and 0.0 <= self.period_jitter < 0.3):
            raise ValueError("pitching law: amplitude_jitter and period_jitter must be in [0, 0.3)")


class PitchingMotion:
    """theta(t), its rate and acceleration for a PitchingLaw, evaluated at any times >= 0."""

    def __init__(self, law: PitchingLaw, horizon: float = 60.0):
        self.law = law
        self._rng = np.random.default_rng(law.seed)
        self._w = math.radians(law.rate_limit_deg_s)
        self._a = math.radians(law.accel_limit_deg_s2)
        # Half cycle k starts at switch_times[k] and moves from levels[k] to levels[k + 1].
        self.switch_times = np.array([0.0])
        self.levels = np.array([0.0])
        self._extend(horizon)

    def _extend(self, t_end: float) -> None:
        law = self.law
        times, levels = list(self.switch_times), list(self.levels)
        sign = 1.0 if len(levels) % 2 == 1 else -1.0
        while times[-1] <= t_end + law.period:
            amp = math.radians(law.amplitude_deg) * (1.0 + law.amplitude_jitter * self._rng.standard_normal())
            half = 0.5 * law.period * (1.0 + law.period_jitter * self._rng.standard_normal())
            levels.append(sign * max(amp, 0.0))
            times.append(times[-1] + max(half, 0.1 * law.period))
            sign = -sign
        self.switch_times, self.levels = np.array(times), np.array(levels)

    def _move(self, tau: np.ndarray, delta: np.ndarray):
        """Rate- and acceleration-limited move by delta, tau seconds after it started."""
        w, a = self._w, self._a
        d = np.abs(delta)
        s = np.sign(delta)
        # Trapezoid when the rate limit is reached, else triangle with peak rate sqrt(a d).
        peak = np.minimum(w, np.sqrt(a * d))
        ta = peak / a  # acceleration (and deceleration) time
        tc = np.where(peak > 0.0, d / np.where(peak > 0.0, peak, 1.0) - ta, 0.0)  # cruise time
        t1, t2, t3 = ta, ta + tc, 2.0 * ta + tc
        pos = np.where(
            tau < t1,
            0.5 * a * tau**2,
            np.where(
                tau < t2,
                0.5 * a * t1**2 + peak * (tau - t1),
                np.where(tau < t3, d - 0.5 * a * np.maximum(t3 - tau, 0.0) ** 2, d),
            ),
        )
        vel = np.where(tau < t1, a * tau, np.where(tau < t2, peak, np.where(tau < t3, a * (t3 - tau), 0.0)))
        acc = np.where(tau < t1, a, np.where(tau < t2, 0.0, np.where(tau < t3, -a, 0.0)))
        return s * pos, s * vel, s * acc

    def __call__(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(theta [rad], theta_dot [rad/s], theta_ddot [rad/s^2]) at times t [s]."""
        t = np.asarray(t, dtype=float)
        if not np.all(np.isfinite(t)) or np.any(t < 0.0):
            raise ValueError("pitching motion: times must be finite and non-negative")
        if t.size and t.max() > self.switch_times[-1] - self.law.period:
            self._extend(float(t.max()) + 60.0)
        k = np.searchsorted(self.switch_times, t, side="right") - 1
        start = self.levels[k]
        delta = self.levels[k + 1] - start
        pos, vel, acc = self._move(t - self.switch_times[k], delta)
        return start + pos, vel, acc

    def mean_amplitude(self, t_end: float) -> float:
        """theta_M of eq. 4.3: mean one-sided amplitude [rad] over the half cycles before t_end."""
        self._extend(t_end)
        n = max(1, int(np.searchsorted(self.switch_times, t_end)))
        return float(np.mean(np.abs(self.levels[1 : n + 1])))


def strouhal(period: float, u_inf: float, lever: float, theta_m: float) -> float:
    """Wake Strouhal number St = 2 f L sin(theta_M) / u_inf (eq. 4.3); f = 1/T [Hz], L [m], u_inf [m/s]."""
    if period <= 0.0 or u_inf <= 0.0:
        raise ValueError(f"strouhal: period and u_inf must be positive, got {period}, {u_inf}")
    return 2.0 / period * lever * math.sin(theta_m) / u_inf
