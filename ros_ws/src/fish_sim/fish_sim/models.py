"""Simulation models behind the simulator node: each advances in time under a torque and
reports the body's kinematics. The node only converts these to messages.

A model has ``advance(duration, torque)``, ``kinematics()`` and ``time``; the torque is held
over ``duration``, which the model splits into integration steps of at most ``dt``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from fish_sim.physics import sleigh


class SimulationDiverged(RuntimeError):
    """The state became non-finite: the simulation stops instead of publishing junk."""


@dataclass(frozen=True)
class Kinematics:
    """Planar kinematics at time t: pose in the fixed frame, velocities in the body frame.

    Units: s, m, rad, m/s, rad/s (dimensionless for the sleigh surrogates). Multi-link
    bodies also list each link's yaw angle and rate, head first.
    """

    t: float
    x: float
    y: float
    heading: float
    u: float
    v: float
    omega: float
    link_names: tuple[str, ...] = ()
    link_angles: tuple[float, ...] = ()
    link_rates: tuple[float, ...] = ()
    joint_names: tuple[str, ...] = field(default=())
    joint_angles: tuple[float, ...] = field(default=())
    joint_rates: tuple[float, ...] = field(default=())


def _substeps(duration: float, dt: float) -> tuple[int, float]:
    if not (math.isfinite(duration) and duration >= 0.0):
        raise ValueError(f"duration must be finite and non-negative, got {duration!r}")
    n = max(1, math.ceil(duration / dt - 1e-9))
    return n, duration / n


class SleighModel:
    """The Chaplygin sleigh of §2.3.1 integrated with RK4 (fish_sim.physics.sleigh)."""

    def __init__(self, params: sleigh.SleighParams, dt: float = 0.01, state0=(0.0, 0.0, 0.0, 0.0, 0.0)):
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be positive and finite, got {dt!r}")
        self.params = params
        self.dt = dt
        self.time = 0.0
        self.state = tuple(float(s) for s in state0)
        if not all(math.isfinite(s) for s in self.state):
            raise ValueError(f"state0 must be finite, got {state0!r}")

    def advance(self, duration: float, torque: float) -> None:
        """Integrate over duration [s] with the torque held constant."""
        n, h = _substeps(duration, self.dt)
        s = self.state
        for _ in range(n):
            s = sleigh.rk4_step(s, torque, h, self.params)
        if not all(math.isfinite(v) for v in s):
            raise SimulationDiverged(
                f"sleigh state became non-finite at t={self.time + duration:.3f} s "
                f"(torque {torque}, last finite state {self.state})"
            )
        self.state = s
        self.time += duration

    def kinematics(self) -> Kinematics:
        x, y, theta, u, omega = self.state
        return Kinematics(t=self.time, x=x, y=y, heading=theta, u=u, v=self.params.b * omega, omega=omega)

    def state_array(self) -> np.ndarray:
        return np.array(self.state)
