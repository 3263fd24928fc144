"""Simulation models behind the simulator node, one interface for every physics.

A model advances by its fixed step ``dt`` under a torque held over the step (``step``), and
reports what the robot's drivers would measure: body kinematics, joint angles, lateral-line
pressures, and, for visualisation and evaluation, the body outlines, the wake vortices and
the scenario's ground truth. The node only converts these to messages.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fish_sim.physics import sleigh
from fish_sim.physics.panel.errors import SimulationDiverged  # one error type for every model

__all__ = ["SimulationDiverged"]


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


@dataclass(frozen=True)
class JointSample:
    """Joint positions [rad] and velocities [rad/s], as sensor_msgs/JointState carries them."""

    names: tuple[str, ...]
    positions: tuple[float, ...]
    velocities: tuple[float, ...]


@dataclass(frozen=True)
class PressureSample:
    """Lateral-line sample: absolute pressures [Pa] at sensor positions (n, 2) in the body frame [m]."""

    pressure: np.ndarray
    positions: np.ndarray
    ambient: float
    variance: float = 0.0


@dataclass(frozen=True)
class Truth:
    """Ground truth of a scenario (for evaluation only)."""

    names: tuple[str, ...]
    values: tuple[float, ...]
    label_names: tuple[str, ...] = ()
    label_values: tuple[str, ...] = ()


def check_finite_state(name: str, t: float, values, last) -> None:
    """Raise SimulationDiverged with a diagnosis when a state is not finite."""
    arr = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise SimulationDiverged(f"{name} state became non-finite at t={t:.4f} s; last finite state {last}")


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

    def step(self, torque: float) -> None:
        """Integrate one step dt [s] with the torque held constant."""
        s = sleigh.rk4_step(self.state, torque, self.dt, self.params)
        check_finite_state("sleigh", self.time + self.dt, s, self.state)
        self.state = s
        self.time += self.dt

    def advance(self, duration: float, torque: float) -> None:
        """Integrate over duration [s] (a whole number of steps) with the torque held."""
        for _ in range(max(1, round(duration / self.dt))):
            self.step(torque)

    def kinematics(self) -> Kinematics:
        x, y, theta, u, omega = self.state
        return Kinematics(t=self.time, x=x, y=y, heading=theta, u=u, v=self.params.b * omega, omega=omega)

    def joints(self) -> JointSample | None:
        return None

    def lateral_line(self) -> PressureSample | None:
        return None

    def outlines(self) -> list[np.ndarray]:
        """The sleigh drawn as a unit-length slender body around the centre of mass."""
        x, y, theta = self.state[:3]
        s = np.linspace(0.0, 2.0 * np.pi, 33)
        local = np.column_stack((0.5 * np.cos(s), 0.08 * np.sin(s)))
        c, sn = math.cos(theta), math.sin(theta)
        return [local @ np.array([[c, sn], [-sn, c]]) + (x, y)]

    def vortices(self) -> tuple[np.ndarray, np.ndarray] | None:
        return None

    def truth(self) -> Truth:
        p = self.params
        return Truth(names=("m", "I", "b", "c_u", "c_omega"), values=(p.m, p.I, p.b, p.c_u, p.c_omega))


class TwoLinkModel:
    """The two-link Chaplygin sleigh of chapter 3, its joint driven by A sin(Omega t) (eq. 3.10).

    Pose and link angles in the rescaled units of §3.2. The commanded torque is not used: the
    chapter's forcing is the joint torque of the parameters.
    """

    uses_torque = False

    def __init__(self, params, dt: float, state0):
        from fish_sim.physics.two_link import model as two_link

        self._tl = two_link
        self.params = params
        self.dt = dt
        self.time = 0.0
        self.state = np.asarray(state0, dtype=float)

    def step(self, torque: float) -> None:
        s = self._tl.step(self.state, self.time, self.dt, self.params)
        check_finite_state("two-link sleigh", self.time + self.dt, s, self.state)
        self.state = s
        self.time += self.dt

    def _conf(self):
        return self._tl.configuration(self.state, self.params)

    def kinematics(self) -> Kinematics:
        c = self._conf()
        th1, u = float(c.theta1), float(self.state[self._tl.UX])
        return Kinematics(
            t=self.time,
            x=float(c.x),
            y=float(c.y),
            heading=th1,
            u=u,
            v=0.0,
            omega=float(c.omega1),
            link_names=("head", "tail"),
            link_angles=(float(c.theta2), th1),
            link_rates=(float(c.omega2), float(c.omega1)),
        )

    def link_poses(self) -> dict[str, tuple[float, float, float]]:
        """Each link's frame in the fixed frame, (x, y, yaw): the tail at the sleigh's contact point, the
        head at the hinge (the frames TF carries)."""
        c = self._conf()
        return {
            "head": (float(c.joint_x), float(c.joint_y), float(c.theta2)),
            "tail": (float(c.x), float(c.y), float(c.theta1)),
        }

    def joints(self) -> JointSample | None:
        delta = float(self.state[self._tl.DELTA])
        return JointSample(("tail_hinge",), (delta,), (float(self.state[self._tl.OMEGA2]),))

    def lateral_line(self) -> PressureSample | None:
        return None

    def outlines(self) -> list[np.ndarray]:
        c = self._conf()
        tail = np.array([[float(c.x), float(c.y)], [float(c.joint_x), float(c.joint_y)]])
        head = np.array([[float(c.joint_x), float(c.joint_y)], [float(c.head_x), float(c.head_y)]])
        return [tail, head]

    def vortices(self) -> tuple[np.ndarray, np.ndarray] | None:
        return None

    def truth(self) -> Truth:
        p = self.params
        return Truth(
            names=("eps", "gamma", "alpha", "c", "A", "Omega"), values=(p.eps, p.gamma, p.alpha, p.c, p.A, p.Omega)
        )


#: Ambient static pressure [Pa]: lateral lines report absolute pressure, as sensor_msgs/FluidPressure does.
P_ATM = 101325.0


def arc_length_stations(vertices: np.ndarray, n: int) -> np.ndarray:
    """n points evenly spaced in arc length around a closed outline (n, 2), starting half a spacing
    after vertex 0 (the trailing edge of a foil), so no sensor sits on the sharp edge."""
    closed = np.vstack((vertices, vertices[:1]))
    seg = np.hypot(*np.diff(closed, axis=0).T)
    s = np.concatenate(([0.0], np.cumsum(seg)))
    targets = (np.arange(n) + 0.5) / n * s[-1]
    return np.column_stack((np.interp(targets, s, closed[:, 0]), np.interp(targets, s, closed[:, 1])))


def lateral_line_on(sim, body: int, n: int, noise: float, seed: int):
    """A lateral line of n sensors evenly spaced in arc length on body ``body`` of a panel simulation.

    The sensors read the absolute surface pressure interpolated along the surface
    (fish_sim.physics.panel.lateral_line), with seeded Gaussian noise of std ``noise`` [Pa].
    """
    from fish_sim.physics.panel.lateral_line import LateralLine

    if n < 1:
        raise ValueError(f"lateral line: number of sensors must be >= 1, got {n}")
    positions = arc_length_stations(sim.bodies[body].outline.vertices, n)
    return LateralLine(sim, body=body, positions=positions, noise_std=noise, seed=seed)


def pressure_sample(lateral_line, ambient: float = P_ATM) -> PressureSample:
    """The current reading of a panel-method lateral line as absolute pressures [Pa]."""
    p = lateral_line.measure()
    return PressureSample(p + ambient, lateral_line.positions, ambient, lateral_line.noise_std**2)


class PanelModel:
    """A scenario on the vortex panel method (fish_sim.physics.panel): one or more bodies in a flow.

    ``body`` is the robot's body (kinematics, lateral line); ``links`` the bodies of a multi-link
    robot, head first, whose relative angles are reported as joints; ``torque_body`` the body
    the reaction-wheel torque acts on (None: the torque command is not used); ``lateral_line`` a
    fish_sim.physics.panel.lateral_line.LateralLine on the robot's body, or None.
    """

    def __init__(
        self,
        sim,
        dt: float,
        body: int = 0,
        links=(),
        link_names=(),
        torque_body: int | None = 0,
        lateral_line=None,
        truth: Truth | None = None,
    ):
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be positive and finite, got {dt!r}")
        self.sim = sim
        self.dt = float(dt)
        self.body = body
        self.links = tuple(links)
        self.link_names = tuple(link_names)
        self.torque_body = torque_body
        self.uses_torque = torque_body is not None
        self._lateral_line = lateral_line
        self._truth = truth or Truth((), ())
        self._tau = np.zeros(len(sim.bodies))

    @property
    def time(self) -> float:
        return self.sim.time

    def step(self, torque: float) -> None:
        if not math.isfinite(torque):
            raise ValueError(f"torque must be finite, got {torque!r}")
        if self.torque_body is not None:
            self._tau[self.torque_body] = torque
        self.sim.step(self.dt, self._tau)

    def kinematics(self) -> Kinematics:
        states = self.sim.states()
        st = states[self.body]
        x, y, th = (float(v) for v in st.pose)
        u, v, w = (float(v) for v in st.velocity)
        return Kinematics(
            t=self.time,
            x=x,
            y=y,
            heading=th,
            u=u,
            v=v,
            omega=w,
            link_names=self.link_names,
            link_angles=tuple(float(states[b].pose[2]) for b in self.links),
            link_rates=tuple(float(states[b].velocity[2]) for b in self.links),
        )

    def link_poses(self) -> dict[str, tuple[float, float, float]]:
        """Each link body's reference pose in the fixed frame, (x, y, yaw), by link name."""
        states = self.sim.states()
        return {name: tuple(float(v) for v in states[b].pose) for b, name in zip(self.links, self.link_names)}

    def joints(self) -> JointSample | None:
        if len(self.links) < 2:
            return None
        states = self.sim.states()
        names, pos, vel = [], [], []
        for a, b, name in zip(self.links[:-1], self.links[1:], self.link_names[1:]):
            names.append(f"{name}_hinge")
            pos.append(float(states[b].pose[2] - states[a].pose[2]))
            vel.append(float(states[b].velocity[2] - states[a].velocity[2]))
        return JointSample(tuple(names), tuple(pos), tuple(vel))

    def lateral_line(self) -> PressureSample | None:
        if self._lateral_line is None:
            return None
        return pressure_sample(self._lateral_line)

    def lateral_line_positions(self) -> np.ndarray | None:
        """Sensor positions (n, 2) in the body frame [m], without taking a sample (noise draws stay put)."""
        return None if self._lateral_line is None else np.asarray(self._lateral_line.positions, dtype=float)

    def outlines(self) -> list[np.ndarray]:
        return self.sim.outlines()

    def vortices(self) -> tuple[np.ndarray, np.ndarray] | None:
        return self.sim.wake()

    def truth(self) -> Truth:
        return self._truth
