"""Surrogate sleigh parameters fitted to swimmer data (§2.4, eq. 2.11).

Data: runs of the plant from rest under tau = A sin t, sampled every dt = 0.1 s; each step gives
(u, omega, tau, u+, omega+). The parameters p = (m, I, b, c_u, c_omega) minimise the squared
one-step (explicit Euler) prediction error of eq. 2.11,
    u+     = u + (b omega^2 - c_u/m u) dt,
    omega+ = omega + (tau - m b omega u - c_omega omega) / (I + m b^2) dt,
where the omega equation carries the damping c_omega of eq. 2.7 (eq. 2.11 as printed drops it,
but p lists it). The quality of a fit is the error in the mean speed u0 of the fitted sleigh
against the plant under the same forcing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from fish_sim.physics.sleigh import SleighParams, simulate


@dataclass(frozen=True)
class Transitions:
    """One-step samples: u, omega, tau, u_next, omega_next (N,) each, at step dt [s]."""

    u: np.ndarray
    omega: np.ndarray
    tau: np.ndarray
    u_next: np.ndarray
    omega_next: np.ndarray
    dt: float

    def __post_init__(self) -> None:
        n = len(self.u)
        for name in ("omega", "tau", "u_next", "omega_next"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"transitions: {name} has {len(getattr(self, name))} samples, u has {n}")
        if n < 5:
            raise ValueError(f"transitions: need at least 5 samples to fit 5 parameters, got {n}")
        for name in ("u", "omega", "tau", "u_next", "omega_next"):
            if not np.all(np.isfinite(getattr(self, name))):
                raise ValueError(f"transitions: {name} has non-finite samples")


@dataclass(frozen=True)
class FitResult:
    params: SleighParams
    rms_residual: float  # of the stacked (u, omega) one-step errors
    u0_plant: float  # mean u over the second half of the run
    u0_surrogate: float

    @property
    def u0_error(self) -> float:
        return abs(self.u0_surrogate - self.u0_plant)


def sine_forcing_run(env, amplitude: float, duration: float = 100.0) -> tuple[Transitions, np.ndarray]:
    """Run env (fish_control.envs, batch 1) from rest under tau = A sin t; returns transitions and u(t).

    A plant that diverges (fish_sim.models.SimulationDiverged) ends the run; what came before is kept.
    """
    from fish_sim.models import SimulationDiverged

    state = env.reset()
    n = int(round(duration / env.dt))
    rows = [state[0]]
    taus = []
    for k in range(n):
        tau = amplitude * np.sin(k * env.dt)
        try:
            state = env.step(np.array([tau]))
        except (SimulationDiverged, ValueError, FloatingPointError):  # a solver's non-finite numbers
            break
        rows.append(state[0])
        taus.append(tau)
    s = np.asarray(rows)
    tr = Transitions(s[:-1, 3], s[:-1, 4], np.asarray(taus), s[1:, 3], s[1:, 4], env.dt)
    return tr, s[:, 3]


def _residuals(theta: np.ndarray, d: Transitions) -> np.ndarray:
    m, inertia, b, c_u, c_w = theta
    ru = d.u + (b * d.omega**2 - c_u / m * d.u) * d.dt - d.u_next
    rw = d.omega + (d.tau - m * b * d.omega * d.u - c_w * d.omega) / (inertia + m * b * b) * d.dt - d.omega_next
    return np.concatenate((ru, rw))


def fit(data: Transitions, initial: SleighParams | None = None) -> SleighParams:
    """Least-squares p of eq. 2.11 (all parameters positive), started from `initial`."""
    x0 = (initial or SleighParams(m=1.0, I=1.0, b=0.1, c_u=0.05, c_omega=0.01)).as_array()
    lo = np.array([1e-4, 1e-4, 0.0, 0.0, 0.0])
    sol = least_squares(_residuals, x0, args=(data,), bounds=(lo, np.inf), x_scale="jac", xtol=1e-12, ftol=1e-12)
    return SleighParams(*(float(v) for v in sol.x))


def fit_and_check(
    data: Transitions, u_plant: np.ndarray, amplitude: float, initial: SleighParams | None = None
) -> FitResult:
    """Fit, then compare the mean speed u0 of the fitted sleigh with the plant's (second half of the run)."""
    p = fit(data, initial)
    duration = len(data.u) * data.dt
    _, states, _ = simulate(p, lambda t: amplitude * np.sin(t), duration, data.dt)
    half = len(u_plant) // 2
    rms = float(np.sqrt(np.mean(_residuals(p.as_array(), data) ** 2)))
    return FitResult(p, rms, float(np.mean(u_plant[half:])), float(np.mean(states[half:, 3])))
