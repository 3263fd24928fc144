"""Two-link Chaplygin sleigh: parameters, right-hand side, integration, energy, configuration.

All quantities are in the rescaled units of §3.2: lengths in l, masses in m, time in the model's
time unit, energy in m l². The reduced state is ξ = (u_x, ω1, ω2, δ): longitudinal velocity of the
knife edge P, tail angular rate θ1', interlink rate δ', interlink angle δ = θ2 - θ1 (eq. 3.5).

The full simulator state appends the pose of the tail: s = (x, y, θ1, u_x, ω1, ω2, δ), with (x, y)
the position of P, which moves along the tail axis (eq. 3.4): x' = u_x cos θ1, y' = u_x sin θ1.

Geometry (eq. A.1 and constraint 3.1): the tail's centre of mass lies ε from P and ε from the joint,
so the tail is 2ε long, and the head's centre of mass lies 1-ε beyond the joint (head 2(1-ε) long).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from . import _generated

#: ε above which no buckled fixed point exists (eq. 3.12): 1 - 1/√2.
EPS_MAX_BUCKLED = 1.0 - 1.0 / math.sqrt(2.0)

#: Link inertia readings (see derivation.INERTIA_READINGS), numerically, as (i1, i2)(ε, γ).
_INERTIA = {
    "appendix": lambda e, g: (g * e * (16 * e**2 + 1), g * (1 - e) * (16 * (1 - e) ** 2 + 1)),
    "section_3_2": lambda e, g: (4 * g * e * (e**2 + 0.25), 4 * g * (1 - e) * ((1 - e) ** 2 + 0.25)),
}

# Indices into the full simulator state.
X, Y, THETA1, UX, OMEGA1, OMEGA2, DELTA = range(7)


def _finite(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


@dataclass(frozen=True)
class TwoLinkParams:
    """Rescaled parameters of the two-link sleigh (§3.2).

    eps: tail length fraction ε, 0 < ε < 1; gamma: rectangle inertia coefficient γ (1/12);
    alpha: rescaled torsional stiffness α = √(K/(m l²)) (√10); c: equal rescaled damping
    c = c_u = c_ω = c_δ ≥ 0 (eq. 3.2); A, Omega: joint torque A sin Ωt (eq. 3.10), Ω ≥ 0;
    inertia_reading: "appendix" (default, the inertias of eqs. A.3-A.5) or "section_3_2".
    """

    eps: float = 0.15
    gamma: float = 1.0 / 12.0
    alpha: float = math.sqrt(10.0)
    c: float = 0.0
    A: float = 0.0
    Omega: float = 21.0
    inertia_reading: str = "appendix"

    def __post_init__(self) -> None:
        for name in ("eps", "gamma", "alpha", "c", "A", "Omega"):
            object.__setattr__(self, name, _finite(name, getattr(self, name)))
        if not 0.0 < self.eps < 1.0:
            raise ValueError(f"eps must lie in (0, 1), got {self.eps}")
        if self.gamma <= 0.0:
            raise ValueError(f"gamma must be positive, got {self.gamma}")
        if self.alpha < 0.0:
            raise ValueError(f"alpha must be non-negative, got {self.alpha}")
        if self.c < 0.0:
            raise ValueError(f"c must be non-negative, got {self.c}")
        if self.Omega < 0.0:
            raise ValueError(f"Omega must be non-negative, got {self.Omega}")
        if self.inertia_reading not in _INERTIA:
            raise ValueError(f"inertia_reading must be one of {sorted(_INERTIA)}, got {self.inertia_reading!r}")

    @property
    def inertias(self) -> tuple[float, float]:
        """Rescaled link inertias (I1', I2') about their centres of mass."""
        return _INERTIA[self.inertia_reading](self.eps, self.gamma)

    @property
    def period(self) -> float:
        """Forcing period T = 2π/Ω (eq. 3.14)."""
        if self.Omega == 0.0:
            raise ValueError("Omega must be positive for a forcing period, got 0")
        return 2.0 * math.pi / self.Omega

    def conservative(self) -> TwoLinkParams:
        """The same sleigh with c = 0 and A = 0 (eq. 3.11)."""
        return dataclasses.replace(self, c=0.0, A=0.0)

    def replace(self, **changes) -> TwoLinkParams:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)


def _xi(xi, name: str = "xi", size: int = 4) -> np.ndarray:
    arr = np.asarray(xi, dtype=float)
    if arr.shape[-1:] != (size,):
        raise ValueError(f"{name} must have last dimension {size}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr


def rhs(t: float, xi, params: TwoLinkParams) -> np.ndarray:
    """ξ' of eq. 3.5, N(ξ) v' = g(ξ) + f(t), for ξ of shape (..., 4)."""
    i1, i2 = params.inertias
    return _generated.rhs(t, np.asarray(xi, float), params.eps, i1, i2, params.alpha, params.c, params.A, params.Omega)


def inertia_matrix(xi, params: TwoLinkParams) -> np.ndarray:
    """N(ξ) of eq. 3.5 / A.2 on (u_x, ω1, ω2); shape (..., 3, 3)."""
    i1, i2 = params.inertias
    return _generated.inertia(_xi(xi), params.eps, i1, i2)


def forces(xi, params: TwoLinkParams) -> np.ndarray:
    """g(ξ) of eqs. 3.6-3.8; shape (..., 3)."""
    i1, i2 = params.inertias
    return _generated.forces(_xi(xi), params.eps, i1, i2, params.alpha, params.c)


def energy(xi, params: TwoLinkParams) -> np.ndarray:
    """Rescaled energy E' = T + V (eqs. A.8-A.9) in units of m l²; shape (...)."""
    i1, i2 = params.inertias
    return _generated.energy(_xi(xi), params.eps, i1, i2, params.alpha)


def power(t: float, xi, params: TwoLinkParams) -> np.ndarray:
    """dE/dt of eq. 3.13: -c (u_x² + ω1² + ω2²) + ω2 A sin Ωt."""
    xi = _xi(xi)
    u, w1, w2 = xi[..., 0], xi[..., 1], xi[..., 2]
    return -params.c * (u**2 + w1**2 + w2**2) + w2 * params.A * np.sin(params.Omega * t)


@dataclass(frozen=True)
class Trajectory:
    """Samples t (n,) and states y (n, ..., k) of an integration."""

    t: np.ndarray
    y: np.ndarray


def _flat_rhs(fun, shape):
    def f(t, z):
        return fun(t, z.reshape(shape)).reshape(-1)

    return f


def integrate(xi0, t_span, params: TwoLinkParams, t_eval=None, rtol=1e-10, atol=1e-12, method="DOP853"):
    """Integrate eq. 3.5 from ξ(t_span[0]) = xi0 (shape (..., 4), batched) with scipy's solve_ivp.

    Returns a Trajectory with y of shape (n_samples, ..., 4).
    """
    xi0 = _xi(xi0, "xi0")
    t0, t1 = (_finite("t_span[0]", t_span[0]), _finite("t_span[1]", t_span[1]))
    sol = solve_ivp(
        _flat_rhs(lambda t, z: rhs(t, z, params), xi0.shape), (t0, t1), xi0.reshape(-1),
        method=method, t_eval=t_eval, rtol=rtol, atol=atol,
    )
    if not sol.success:
        raise RuntimeError(f"integration failed: {sol.message}")
    return Trajectory(sol.t, sol.y.T.reshape((sol.t.size,) + xi0.shape))


def full_rhs(t: float, state, params: TwoLinkParams) -> np.ndarray:
    """Time derivative of the simulator state s = (x, y, θ1, u_x, ω1, ω2, δ) (eqs. 3.4, 3.5)."""
    s = np.asarray(state, float)
    xi = s[..., UX:]
    dxi = rhs(t, xi, params)
    th = s[..., THETA1]
    u = s[..., UX]
    pose = np.stack((u * np.cos(th), u * np.sin(th), s[..., OMEGA1]), axis=-1)
    return np.concatenate((pose, dxi), axis=-1)


def step(state, t: float, dt: float, params: TwoLinkParams, max_substep: float = 1e-3) -> np.ndarray:
    """Advance the simulator state by dt with classical RK4 substeps of at most max_substep.

    For a fixed-rate simulator node; state has shape (..., 7), t is the time at the start of the
    step (the forcing phase). With the default substep the error on the turning gait (E ≈ 300,
    ~21 rad/s oscillation) is about 1e-9 of the state's magnitude per time unit.
    """
    s = _xi(state, "state", 7)
    dt = _finite("dt", dt)
    if dt < 0.0:
        raise ValueError(f"dt must be non-negative, got {dt}")
    if not max_substep > 0.0:
        raise ValueError(f"max_substep must be positive, got {max_substep}")
    n = max(1, math.ceil(dt / max_substep))
    h = dt / n
    for k in range(n):
        tk = t + k * h
        k1 = full_rhs(tk, s, params)
        k2 = full_rhs(tk + h / 2, s + h / 2 * k1, params)
        k3 = full_rhs(tk + h / 2, s + h / 2 * k2, params)
        k4 = full_rhs(tk + h, s + h * k3, params)
        s = s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return s


def integrate_full(state0, t_span, params: TwoLinkParams, t_eval=None, rtol=1e-10, atol=1e-12):
    """Integrate the simulator state (x, y, θ1, u_x, ω1, ω2, δ) with solve_ivp (DOP853)."""
    s0 = _xi(state0, "state0", 7)
    sol = solve_ivp(
        _flat_rhs(lambda t, z: full_rhs(t, z, params), s0.shape), tuple(map(float, t_span)), s0.reshape(-1),
        method="DOP853", t_eval=t_eval, rtol=rtol, atol=atol,
    )
    if not sol.success:
        raise RuntimeError(f"integration failed: {sol.message}")
    return Trajectory(sol.t, sol.y.T.reshape((sol.t.size,) + s0.shape))


@dataclass(frozen=True)
class Configuration:
    """Pose of both links for a simulator to publish (rescaled lengths, rad, rad per time unit).

    x, y: knife edge P; theta1, theta2: absolute link angles (θ2 = θ1 + δ); omega1, omega2:
    absolute link rates θ1' = ω1, θ2' = ω1 + ω2; joint_x, joint_y: revolute joint; head_x,
    head_y: head tip.
    """

    x: np.ndarray
    y: np.ndarray
    theta1: np.ndarray
    theta2: np.ndarray
    omega1: np.ndarray
    omega2: np.ndarray
    joint_x: np.ndarray
    joint_y: np.ndarray
    head_x: np.ndarray
    head_y: np.ndarray


def configuration(state, params: TwoLinkParams) -> Configuration:
    """Reconstruct x, y, θ1, θ2 and both link rates from the simulator state (..., 7)."""
    s = _xi(state, "state", 7)
    th1 = s[..., THETA1]
    th2 = th1 + s[..., DELTA]
    tail, head = 2.0 * params.eps, 2.0 * (1.0 - params.eps)
    jx = s[..., X] + tail * np.cos(th1)
    jy = s[..., Y] + tail * np.sin(th1)
    return Configuration(
        x=s[..., X], y=s[..., Y], theta1=th1, theta2=th2,
        omega1=s[..., OMEGA1], omega2=s[..., OMEGA1] + s[..., OMEGA2],
        joint_x=jx, joint_y=jy, head_x=jx + head * np.cos(th2), head_y=jy + head * np.sin(th2),
    )


def initial_state(xi0, x: float = 0.0, y: float = 0.0, theta1: float = 0.0) -> np.ndarray:
    """Simulator state from a reduced state ξ0 and the pose of the knife edge."""
    xi0 = _xi(xi0, "xi0")
    pose = np.broadcast_to(np.array([_finite("x", x), _finite("y", y), _finite("theta1", theta1)]), xi0.shape[:-1] + (3,))
    return np.concatenate((pose, xi0), axis=-1)
