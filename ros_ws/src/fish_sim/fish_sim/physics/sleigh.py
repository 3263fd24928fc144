"""The Chaplygin sleigh with an internal reaction-wheel torque (dissertation §2.3.1).

State ``s = (x, y, theta, u, omega)``: position of the centre of mass in the fixed frame,
heading, the forward velocity ``u`` at the knife edge and the yaw rate. The knife edge sits a
distance ``b`` behind the centre of mass and forbids sideways slip (eq. 2.1), so the
centre-of-mass lateral velocity is ``v = b * omega``. Dimensionless units as in §2.4.

Three implementations of one right-hand side, each with the same classical RK4 step and the
torque held constant over a step (zero-order hold, as a controller's command is):

- :func:`rhs` / :func:`rk4_step`: one sleigh in plain Python floats, the reference;
- :func:`rhs_batch` / :func:`rk4_step_batch`: ``B`` sleighs in numpy, parameters per sleigh;
- :class:`TorchSleighBatch`: ``B`` sleighs in torch, for policy training (thousands per step).

Tests check that all three agree to 1e-12.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

STATE_NAMES = ("x", "y", "theta", "u", "omega")


@dataclass(frozen=True)
class SleighParams:
    """Sleigh parameters p = (m, I, b, c_u, c_omega) of §2.4 (dimensionless).

    m: mass; I: moment of inertia about the centre of mass; b: distance from the centre of
    mass forward of the knife edge; c_u, c_omega: linear damping of u and omega (eq. 2.6-2.7).
    """

    m: float
    I: float  # noqa: E741 - the dissertation's name for the moment of inertia
    b: float
    c_u: float
    c_omega: float

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"sleigh parameter {f.name} must be a finite number, got {value!r}")
        if self.m <= 0.0:
            raise ValueError(f"sleigh parameter m must be positive, got {self.m}")
        if self.I <= 0.0:
            raise ValueError(f"sleigh parameter I must be positive, got {self.I}")
        if self.b < 0.0:
            raise ValueError(f"sleigh parameter b must be non-negative, got {self.b}")
        if self.c_u < 0.0:
            raise ValueError(f"sleigh parameter c_u must be non-negative, got {self.c_u}")
        if self.c_omega < 0.0:
            raise ValueError(f"sleigh parameter c_omega must be non-negative, got {self.c_omega}")

    def as_array(self) -> np.ndarray:
        """(m, I, b, c_u, c_omega) as a float64 array of shape (5,)."""
        return np.array([self.m, self.I, self.b, self.c_u, self.c_omega], dtype=np.float64)


#: The surrogates fitted to the swimmer in §2.4: at tau = sin t (low speed, u0 = 0.606) and at
#: tau = 1.2 sin t (high speed, u0 = 1.90).
PRESETS: dict[str, SleighParams] = {
    "low_speed": SleighParams(m=0.93, I=0.98, b=0.068, c_u=0.041, c_omega=0.0043),
    "high_speed": SleighParams(m=0.36, I=0.93, b=0.17, c_u=0.026, c_omega=0.058),
}


def preset(name: str) -> SleighParams:
    """The named parameter preset of §2.4 ('low_speed' or 'high_speed')."""
    try:
        return PRESETS[name]
    except KeyError:
        raise ValueError(f"unknown sleigh preset {name!r}; choose one of {sorted(PRESETS)}") from None


def _check_finite(name: str, value) -> None:
    if not np.all(np.isfinite(value)):
        raise ValueError(f"{name} must be finite, got {value!r}")


# --- reference: one sleigh, plain floats --------------------------------------------------


def rhs(state: tuple[float, ...], tau: float, p: SleighParams) -> tuple[float, ...]:
    """Time derivative of (x, y, theta, u, omega), eqs. 2.6-2.10."""
    _x, _y, theta, u, omega = state
    du = p.b * omega * omega - p.c_u / p.m * u  # eq. 2.6
    domega = (tau - p.m * p.b * omega * u - p.c_omega * omega) / (p.I + p.m * p.b * p.b)  # eq. 2.7
    dtheta = omega  # eq. 2.8
    dx = u * math.cos(theta) - omega * p.b * math.sin(theta)  # eq. 2.9
    dy = u * math.sin(theta) + omega * p.b * math.cos(theta)  # eq. 2.10
    return (dx, dy, dtheta, du, domega)


def rk4_step(state: tuple[float, ...], tau: float, dt: float, p: SleighParams) -> tuple[float, ...]:
    """One classical RK4 step of length dt with the torque tau held over the step."""
    if not math.isfinite(tau):
        raise ValueError(f"torque must be finite, got {tau!r}")
    k1 = rhs(state, tau, p)
    k2 = rhs(tuple(s + 0.5 * dt * k for s, k in zip(state, k1)), tau, p)
    k3 = rhs(tuple(s + 0.5 * dt * k for s, k in zip(state, k2)), tau, p)
    k4 = rhs(tuple(s + dt * k for s, k in zip(state, k3)), tau, p)
    return tuple(s + dt / 6.0 * (a + 2.0 * b + 2.0 * c + d) for s, a, b, c, d in zip(state, k1, k2, k3, k4))


# --- batched numpy ------------------------------------------------------------------------


def params_batch(params: SleighParams | list[SleighParams], batch: int) -> np.ndarray:
    """Parameters as a (B, 5) array: one SleighParams for all, or one per sleigh."""
    if isinstance(params, SleighParams):
        return np.tile(params.as_array(), (batch, 1))
    if len(params) != batch:
        raise ValueError(f"got {len(params)} parameter sets for a batch of {batch} sleighs")
    return np.stack([p.as_array() for p in params])


def rhs_batch(states: np.ndarray, tau: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Eqs. 2.6-2.10 for B sleighs: states (B, 5), tau (B,), p (B, 5) -> (B, 5)."""
    theta, u, omega = states[:, 2], states[:, 3], states[:, 4]
    m, inertia, b, c_u, c_w = p.T
    out = np.empty_like(states)
    out[:, 0] = u * np.cos(theta) - omega * b * np.sin(theta)
    out[:, 1] = u * np.sin(theta) + omega * b * np.cos(theta)
    out[:, 2] = omega
    out[:, 3] = b * omega * omega - c_u / m * u
    out[:, 4] = (tau - m * b * omega * u - c_w * omega) / (inertia + m * b * b)
    return out


def rk4_step_batch(states: np.ndarray, tau: np.ndarray, dt: float, p: np.ndarray) -> np.ndarray:
    """One RK4 step for B sleighs, each with its torque held over the step."""
    tau = np.broadcast_to(np.asarray(tau, dtype=np.float64), states.shape[:1])
    _check_finite("torque", tau)
    k1 = rhs_batch(states, tau, p)
    k2 = rhs_batch(states + 0.5 * dt * k1, tau, p)
    k3 = rhs_batch(states + 0.5 * dt * k2, tau, p)
    k4 = rhs_batch(states + dt * k3, tau, p)
    return states + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def simulate(
    params: SleighParams,
    torque,
    t_end: float,
    dt: float,
    state0=(0.0, 0.0, 0.0, 0.0, 0.0),
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Integrate one sleigh from state0 to t_end with the reference RK4.

    torque: a number, or a function of time whose value at the start of each step is held
    over that step. Returns times (n+1,), states (n+1, 5) and the applied torques (n,).
    """
    _check_finite("state0", np.asarray(state0, dtype=float))
    if not (dt > 0.0 and math.isfinite(dt)):
        raise ValueError(f"dt must be positive and finite, got {dt!r}")
    n = int(round(t_end / dt))
    times = np.arange(n + 1) * dt
    states = np.empty((n + 1, 5))
    taus = np.empty(n)
    s = tuple(float(v) for v in state0)
    states[0] = s
    for k in range(n):
        tau = float(torque(times[k])) if callable(torque) else float(torque)
        taus[k] = tau
        s = rk4_step(s, tau, dt, params)
        states[k + 1] = s
    return times, states, taus


# --- batched torch ------------------------------------------------------------------------


class TorchSleighBatch:
    """B sleighs integrated with RK4 in torch (CPU), parameters per sleigh.

    The same right-hand side as :func:`rhs_batch`, written in torch so that a policy can be
    trained on thousands of sleighs per step without leaving torch.
    """

    def __init__(self, params: np.ndarray, dtype=None):
        import torch

        self._torch = torch
        self.dtype = dtype or torch.float64
        p = torch.as_tensor(np.asarray(params, dtype=np.float64), dtype=self.dtype)
        if p.ndim != 2 or p.shape[1] != 5:
            raise ValueError(f"params must have shape (B, 5), got {tuple(p.shape)}")
        self.m, self.inertia, self.b, self.c_u, self.c_w = p.unbind(dim=1)

    def rhs(self, s, tau):
        """Eqs. 2.6-2.10 for a (B, 5) state tensor and a (B,) torque tensor."""
        torch = self._torch
        theta, u, omega = s[:, 2], s[:, 3], s[:, 4]
        return torch.stack(
            (
                u * torch.cos(theta) - omega * self.b * torch.sin(theta),
                u * torch.sin(theta) + omega * self.b * torch.cos(theta),
                omega,
                self.b * omega * omega - self.c_u / self.m * u,
                (tau - self.m * self.b * omega * u - self.c_w * omega) / (self.inertia + self.m * self.b**2),
            ),
            dim=1,
        )

    def step(self, s, tau, dt: float):
        """One RK4 step with each torque held over the step."""
        torch = self._torch
        if not bool(torch.isfinite(tau).all()):
            raise ValueError("torque must be finite")
        k1 = self.rhs(s, tau)
        k2 = self.rhs(s + 0.5 * dt * k1, tau)
        k3 = self.rhs(s + 0.5 * dt * k2, tau)
        k4 = self.rhs(s + dt * k3, tau)
        return s + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
