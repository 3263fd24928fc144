"""How a body moves: fixed, prescribed, or free on a spring (transverse, eq. 6.3; torsional, eq. 5.3).

A motion gives the body frame's pose (x, y, θ) [m, m, rad] and the velocity (u, v, ω) of its origin
[m/s, m/s, rad/s] at the end of each step.  The free ones are coupled to the fluid inside the solver's
predictor-corrector step, stabilised against the added mass (solver.py's docstring says how):

    predictor:  (m + m_a) a⁰ = F_n + m_a a_n - c q̇_n - k (q_n - q_rest)
    corrector:  (m + m_a) aᵏ⁺¹ = Fᵏ + m_a aᵏ - c q̇_mid - k (q_mid - q_rest),   k = 0, 1, ...

with F the generalised fluid load of the last fluid stage and m_a an estimate of the added mass (the
potential-flow value of the shape).  At convergence m a = F - c q̇ - k q exactly; the iteration contracts
by |m_a - m_a,true| / (m + m_a), so it stays stable at mass ratios far below one where the plain
explicit coupling (m_a = 0, contraction m_a,true / m) diverges.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Kinematics:
    """Pose (x, y, θ) of the body frame and velocity (u, v, ω) of its origin, world frame."""

    pose: tuple[float, float, float]
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def point_velocity(self, x, y):
        """Rigid-body velocity (u - ω (y - y0), v + ω (x - x0)) at world points [m/s]."""
        x0, y0, _ = self.pose
        u, v, w = self.velocity
        return u - w * (y - y0), v + w * (x - x0)


@dataclass(frozen=True)
class Load:
    """Fluid load on a body: force (fx, fy) [N/m] and moment mz [N m/m] about the world point ``origin``."""

    fx: float = 0.0
    fy: float = 0.0
    mz: float = 0.0
    origin: tuple[float, float] = (0.0, 0.0)

    def moment_about(self, x: float, y: float) -> float:
        """The moment about another world point (x, y) [N m/m]."""
        return self.mz + (self.origin[0] - x) * self.fy - (self.origin[1] - y) * self.fx


def _finite(name: str, value) -> float:
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


class Motion:
    """Base: a motion that ignores the fluid (fixed or prescribed)."""

    coupled = False

    def start(self) -> Kinematics:
        raise NotImplementedError

    def predict(self, t: float, dt: float, load: Load) -> Kinematics:
        """Kinematics at t + dt for the fluid's predictor stage."""
        raise NotImplementedError

    def correct(self, t: float, dt: float, load: Load) -> Kinematics:
        """Kinematics at t + dt given the load of the last fluid stage (called once per sub-iteration)."""
        return self.predict(t, dt, load)

    def accept(self) -> None:
        """The step is over: the last corrected state becomes the current one."""


class Fixed(Motion):
    """A body at rest at ``pose``."""

    def __init__(self, pose=(0.0, 0.0, 0.0)):
        self.kin = Kinematics(tuple(_finite("fixed.pose", c) for c in pose))

    def start(self) -> Kinematics:
        return self.kin

    def predict(self, t, dt, load):
        return self.kin


class Prescribed(Motion):
    """A body that follows ``law(t) -> (x, y, θ)``; ``velocity(t) -> (u, v, ω)`` or central differences."""

    def __init__(self, law: Callable[[float], tuple], velocity: Callable[[float], tuple] | None = None,
                 h: float = 1e-6):
        if not callable(law):
            raise ValueError("prescribed.law must be callable t -> (x, y, theta)")
        self.law, self.velocity, self.h = law, velocity, h

    def at(self, t: float) -> Kinematics:
        pose = tuple(_finite("prescribed.law(t)", c) for c in self.law(t))
        if self.velocity is not None:
            vel = tuple(_finite("prescribed.velocity(t)", c) for c in self.velocity(t))
        else:
            a, b = np.asarray(self.law(t + self.h)), np.asarray(self.law(t - self.h))
            vel = tuple(float(c) for c in (a - b) / (2 * self.h))
        return Kinematics(pose, vel)

    def start(self) -> Kinematics:
        return self.at(0.0)

    def predict(self, t, dt, load):
        return self.at(t + dt)


def heave(amplitude: float, omega: float, pose=(0.0, 0.0, 0.0), phase: float = 0.0) -> Prescribed:
    """y(t) = y0 + A sin(ω t + φ) [m], everything else fixed."""
    x0, y0, th0 = pose
    return Prescribed(lambda t: (x0, y0 + amplitude * math.sin(omega * t + phase), th0),
                      lambda t: (0.0, amplitude * omega * math.cos(omega * t + phase), 0.0))


def pitch(amplitude: float, omega: float, pivot=(0.0, 0.0), theta0: float = 0.0, pivot_body=(0.0, 0.0),
          phase: float = 0.0) -> Prescribed:
    """θ(t) = θ0 + A sin(ω t + φ) [rad] about the world point ``pivot`` (the body-frame point ``pivot_body``)."""
    def law(t):
        th = theta0 + amplitude * math.sin(omega * t + phase)
        c, s = math.cos(th), math.sin(th)
        return (pivot[0] - (c * pivot_body[0] - s * pivot_body[1]), pivot[1] - (s * pivot_body[0] + c * pivot_body[1]), th)

    def vel(t):
        w = amplitude * omega * math.cos(omega * t + phase)
        x, y, _ = law(t)
        return (-w * (y - pivot[1]), w * (x - pivot[0]), w)

    return Prescribed(law, vel)


class _Oscillator(Motion):
    """One degree of freedom q with inertia m, stiffness k, damping c and an added-mass estimate m_a."""

    coupled = True

    def __init__(self, inertia, stiffness, damping, added, q0=0.0, qd0=0.0, rest=0.0, prefix="spring"):
        self.m = _finite(f"{prefix}.inertia", inertia)
        self.k = _finite(f"{prefix}.stiffness", stiffness)
        self.c = _finite(f"{prefix}.damping", damping)
        self.ma = _finite(f"{prefix}.added_mass", added)
        if self.m <= 0:
            raise ValueError(f"{prefix}.inertia must be > 0, got {inertia!r}")
        if self.k < 0 or self.c < 0 or self.ma < 0:
            raise ValueError(f"{prefix}: stiffness, damping and added mass must be >= 0, got {self.k}, {self.c}, {self.ma}")
        self.rest = _finite(f"{prefix}.rest", rest)
        self.q, self.qd, self.qdd = _finite(f"{prefix}.q0", q0), _finite(f"{prefix}.qd0", qd0), 0.0
        self._new = (self.q, self.qd, self.qdd)

    def generalised(self, load: Load) -> float:
        raise NotImplementedError

    def kinematics(self, q: float, qd: float) -> Kinematics:
        raise NotImplementedError

    def start(self) -> Kinematics:
        return self.kinematics(self.q, self.qd)

    def _from_acceleration(self, dt, a):
        qd = self.qd + dt * a
        q = self.q + 0.5 * dt * (self.qd + qd)
        self._new = (q, qd, a)
        return self.kinematics(q, qd)

    def predict(self, t, dt, load):
        a = (self.generalised(load) + self.ma * self.qdd - self.c * self.qd - self.k * (self.q - self.rest)) / (self.m + self.ma)
        return self._from_acceleration(dt, a)

    def correct(self, t, dt, load):
        q1, qd1, a_last = self._new
        q_mid, qd_mid = 0.5 * (self.q + q1), 0.5 * (self.qd + qd1)
        a = (self.generalised(load) + self.ma * a_last - self.c * qd_mid - self.k * (q_mid - self.rest)) / (self.m + self.ma)
        return self._from_acceleration(dt, a)

    def accept(self):
        self.q, self.qd, self.qdd = self._new


class TransverseSpring(_Oscillator):
    """Free across the stream on a spring and damper (eq. 6.3): m ÿ + c ẏ + k y = F_y (per unit span).

    The body's origin is at (x0, y0 + y); θ stays θ0.  ``added_mass`` [kg/m] is the stabilisation's
    estimate (a circle of diameter D: ρ π D² / 4).
    """

    def __init__(self, mass, stiffness, damping, pose=(0.0, 0.0, 0.0), added_mass=0.0, y0=0.0, v0=0.0):
        self.pose0 = tuple(_finite("transverse_spring.pose", c) for c in pose)
        super().__init__(mass, stiffness, damping, added_mass, y0, v0, 0.0, "transverse_spring")

    @classmethod
    def reduced(cls, mass_ratio: float, damping_ratio: float, reduced_velocity: float, diameter: float,
                speed: float, density: float = 1000.0, pose=(0.0, 0.0, 0.0), y0: float = 0.0) -> TransverseSpring:
        """From m* = m / (ρ π D²/4), ζ = c / (2 √(k m)) and U* = U / (f_n D), f_n = √(k/m) / 2π (§6.2.1);
        released from rest at y0 [m] off its rest position."""
        for name, v in (("mass_ratio", mass_ratio), ("reduced_velocity", reduced_velocity), ("diameter", diameter),
                        ("speed", speed), ("density", density)):
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"transverse_spring.{name} must be > 0, got {v!r}")
        if not (math.isfinite(damping_ratio) and damping_ratio >= 0):
            raise ValueError(f"transverse_spring.damping_ratio must be >= 0, got {damping_ratio!r}")
        m_d = density * math.pi * diameter**2 / 4.0
        m = mass_ratio * m_d
        fn = speed / (reduced_velocity * diameter)
        k = m * (2 * math.pi * fn) ** 2
        return cls(m, k, 2.0 * damping_ratio * math.sqrt(k * m), pose, added_mass=m_d, y0=y0)

    def generalised(self, load):
        return load.fy

    def kinematics(self, q, qd):
        x0, y0, th0 = self.pose0
        return Kinematics((x0, y0 + q, th0), (0.0, qd, 0.0))


class TorsionalSpring(_Oscillator):
    """Pinned at the world point ``pivot`` (the body-frame point ``pivot_body``) on a torsional spring and
    damper (eq. 5.3): I θ̈ + c θ̇ + k (θ - θ_rest) = M_pivot.

    ``inertia`` [kg m²/m] about the pivot; ``added_inertia`` the stabilisation's estimate (a plate of
    chord 2b pitching about its leading edge: ρ π b⁴ (1/8 + 1)).
    """

    def __init__(self, inertia, stiffness, damping, pivot=(0.0, 0.0), pivot_body=(0.0, 0.0), theta_rest=0.0,
                 added_inertia=0.0, theta0=None, omega0=0.0):
        self.pivot = tuple(_finite("torsional_spring.pivot", c) for c in pivot)
        self.pivot_body = tuple(_finite("torsional_spring.pivot_body", c) for c in pivot_body)
        th0 = theta_rest if theta0 is None else theta0
        super().__init__(inertia, stiffness, damping, added_inertia, th0, omega0, theta_rest, "torsional_spring")

    def generalised(self, load):
        return load.moment_about(*self.pivot)

    def kinematics(self, q, qd):
        c, s = math.cos(q), math.sin(q)
        bx, by = self.pivot_body
        x = self.pivot[0] - (c * bx - s * by)
        y = self.pivot[1] - (s * bx + c * by)
        return Kinematics((x, y, q), (-qd * (y - self.pivot[1]), qd * (x - self.pivot[0]), qd))
