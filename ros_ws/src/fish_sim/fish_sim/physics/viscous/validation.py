"""Validation cases of the viscous solver against exact and classical solutions (run by
``bench/viscous_validation.py``; small versions in the tests).

- Taylor-Green vortex decay in a periodic box (exact: the initial field times exp(-2νk²t)).
- Schäfer & Turek (1996) 2D-1 (Re 20, steady) and 2D-2 (Re 100, periodic): channel 2.2 x 0.41 m,
  cylinder D = 0.1 m at (0.2, 0.2), ν = 1e-3 m²/s, parabolic inflow, no-slip walls.
- The unbounded cylinder at Re 40 (steady: drag, recirculation length) and Re 100 (shedding).
- The added mass of a circle oscillating in fluid at rest (Stokes-Wang), and a free cylinder at m* = 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from .body import Body
from .boundaries import Boundaries, ConvectiveOutflow, Inflow, Wall
from .grid import Grid
from .motion import Fixed, Prescribed, TransverseSpring
from .shapes import Circle
from .solver import FluidParams, ViscousFlow

ST_CD1, ST_DP1 = 5.58, 0.1174  # 2D-1 (Schäfer & Turek 1996, Table 3 ranges' centres)
ST_ST2, ST_CDMAX2, ST_CLMAX2, ST_DP2 = 0.300, 3.23, 1.00, 2.48  # 2D-2


def stokes_wang_cm(beta: float) -> float:
    """In-phase (inertia) coefficient of a circle oscillating in fluid at rest, Stokes-Wang:
    C_m = 1 + 4 (πβ)^-1/2 + (πβ)^-3/2 with the Stokes number β = D² f / ν."""
    pb = math.pi * beta
    return 1.0 + 4.0 * pb**-0.5 + pb**-1.5


def pow2_multiple(n: float, m: int = 16) -> int:
    """The multiple of ``m`` nearest n (a size the multigrid coarsens well), at least ``m``."""
    return max(m, int(round(n / m)) * m)


# ---- Taylor-Green ------------------------------------------------------------------------------------
def taylor_green(n: int, nu: float = 0.01, duration: float = 1.0, dtype=torch.float64, device="cpu",
                 compile: bool = False) -> float:
    """Max error of u after ``duration`` [s] on an n x n periodic box of side 2π m (k = 1, U = 1 m/s)."""
    g = Grid(n, n, 2 * math.pi / n, dtype=dtype, device=device)

    def init(x, y):
        return -torch.cos(x) * torch.sin(y), torch.sin(x) * torch.cos(y)

    f = ViscousFlow(g, Boundaries.periodic(), FluidParams(nu=nu, density=1.0, reference_speed=1.0,
                                                          poisson_tol=1e-7, compile=compile), initial=init)
    f.advance(duration)
    xu, yu = g.axes("u")
    X, Y = torch.meshgrid(xu, yu, indexing="ij")
    exact = -torch.cos(X) * torch.sin(Y) * math.exp(-2 * nu * f.time)
    return float((f.u - exact)[2:-2, 2:-2].abs().max())


def observed_order(ns, errors) -> float:
    """Least-squares slope of log(error) against log(1/n)."""
    h = np.log(1.0 / np.asarray(ns, dtype=float))
    return float(np.polyfit(h, np.log(np.asarray(errors, dtype=float)), 1)[0])


# ---- cylinders ------------------------------------------------------------------------------------------
@dataclass
class Series:
    """Force coefficients against time of one body, and the samples of two surface probes."""

    t: np.ndarray
    cd: np.ndarray
    cl: np.ndarray
    dp: np.ndarray
    y: np.ndarray


def schafer_turek(case: int, cells_per_d: float, duration: float, dtype=torch.float32, compile: bool = False,
                  progress=None, eps: float = FluidParams.eps, cfl: float = 0.8, slip_compensation: bool = FluidParams.slip_compensation):
    """The Schäfer-Turek channel (case 1: Re 20, case 2: Re 100) at about ``cells_per_d``; (flow, Series).

    The channel height is an exact number of cells (a multiple of 16, so cells_per_d is rounded); ``eps``,
    ``cfl`` and ``slip_compensation`` as in FluidParams (the wall study of bench/viscous_wall_study.py
    varies them)."""
    u_max = 0.3 if case == 1 else 1.5
    ny = pow2_multiple(4.1 * cells_per_d)
    dx = 0.41 / ny
    nx = pow2_multiple(2.2 / dx)
    g = Grid(nx, ny, dx, dtype=dtype)
    body = Body(Circle(0.05), Fixed((0.2, 0.2, 0.0)), "cylinder")
    f = ViscousFlow(g, Boundaries(Inflow(u_max, "parabolic"), ConvectiveOutflow(), Wall(False), Wall(False)),
                    FluidParams(nu=1e-3, density=1.0, compile=compile, eps=eps, cfl=cfl,
                                slip_compensation=slip_compensation), [body])
    return f, _record(f, body, 2.0 / 3.0 * u_max, 0.1, duration, progress)


def _record(f: ViscousFlow, body: Body, speed: float, diameter: float, duration: float, progress=None,
            probes=((-0.5, 0.0), (0.5, 0.0))) -> Series:
    q = 0.5 * f.fluid.density * speed**2 * diameter
    pts = torch.tensor(probes, dtype=torch.float64) * diameter
    rows = []
    end = f.time + duration
    while f.time < end:
        f.step()
        ld = body.load
        sp = f.surface_pressure(body, pts)
        rows.append((f.time, ld.fx / q, ld.fy / q, float(sp[0] - sp[1]), body.kin.pose[1]))
        if progress is not None:
            progress(f)
    a = np.asarray(rows)
    return Series(a[:, 0], a[:, 1], a[:, 2], a[:, 3], a[:, 4])


def cylinder(re: float, cells_per_d: float, width_d: float, length_d: float, upstream_d: float, duration_d: float,
             dtype=torch.float32, compile: bool = False, perturb: bool = True, progress=None, eps: float = FluidParams.eps,
             slip_compensation: bool = FluidParams.slip_compensation):
    """A circle of diameter 1 m in a uniform stream of 1 m/s between slip walls ``width_d`` apart;
    ``duration_d`` convective times.  The wake is kicked into shedding by a brief rotation-like
    perturbation of the inflow's first cells when ``perturb``; ``eps`` and ``slip_compensation`` as in
    FluidParams.  Returns (flow, body, Series)."""
    d = 1.0
    dx = d / cells_per_d
    nx, ny = pow2_multiple(length_d * cells_per_d), pow2_multiple(width_d * cells_per_d)
    g = Grid(nx, ny, dx, origin=(-upstream_d, -0.5 * ny * dx), dtype=dtype)
    body = Body(Circle(0.5), Fixed((0.0, 0.0, 0.0)), "cylinder")

    def init(x, y):
        u = torch.ones_like(x)
        v = torch.zeros_like(x)
        if perturb:  # a small asymmetric disturbance behind the body starts the shedding early
            v = 0.1 * torch.exp(-((x - 1.5) ** 2 + (y - 0.3) ** 2))
        return u, v

    f = ViscousFlow(g, Boundaries(Inflow(1.0), ConvectiveOutflow(), Wall(True), Wall(True)),
                    FluidParams(nu=1.0 / re, density=1.0, compile=compile, eps=eps,
                                slip_compensation=slip_compensation), [body], initial=init)
    return f, body, _record(f, body, 1.0, d, duration_d, progress)


def recirculation_length(f: ViscousFlow, diameter: float = 1.0, centre=(0.0, 0.0)) -> float:
    """Length of the closed wake behind a cylinder [D]: from its rear point to where u on the wake
    centreline turns positive."""
    x = torch.linspace(centre[0] + 0.5 * diameter, centre[0] + 10 * diameter, 2000, dtype=torch.float64)
    y = torch.full_like(x, centre[1])
    u, _ = f.velocity_at(x, y)
    u = u.double().cpu().numpy()
    xs = x.numpy()
    k = np.nonzero((u[:-1] < 0) & (u[1:] >= 0))[0]
    if len(k) == 0:
        return 0.0
    i = k[-1] if u[0] < 0 else k[0]
    xz = xs[i] - u[i] * (xs[i + 1] - xs[i]) / (u[i + 1] - u[i])
    return float((xz - (centre[0] + 0.5 * diameter)) / diameter)


def dominant_frequency(t: np.ndarray, s: np.ndarray) -> float:
    """Frequency [1/s] of the mean-upcrossings of s(t) (the average period between them)."""
    s = s - s.mean()
    up = np.nonzero((s[:-1] < 0) & (s[1:] >= 0))[0]
    if len(up) < 3:
        return float("nan")
    tc = t[up] - s[up] * (t[up + 1] - t[up]) / (s[up + 1] - s[up])
    return float(1.0 / np.mean(np.diff(tc)))


# ---- added mass ---------------------------------------------------------------------------------------
def added_mass(cells_per_d: float, beta: float = 200.0, kc: float = 0.3, periods: float = 4.0, box_d: float = 24.0,
               dtype=torch.float32, compile: bool = False, eps: float = FluidParams.eps, slip_compensation: bool = FluidParams.slip_compensation):
    """C_m of a circle (D = 1 m) heaving x = A sin ωt in a closed box of fluid at rest (β = D² f / ν,
    KC = 2π A / D): the force's least-squares fit F = -C_m ρ (π D²/4) ẍ + b ẋ over the last
    ``periods`` - 1 periods.  Returns (C_m, the Stokes-Wang value)."""
    d, f_hz = 1.0, 1.0
    nu = d * d * f_hz / beta
    omega = 2 * math.pi * f_hz
    amp = kc * d / (2 * math.pi)
    n = pow2_multiple(box_d * cells_per_d)
    g = Grid(n, n, d / cells_per_d, origin=(-0.5 * n * d / cells_per_d,) * 2, dtype=dtype)
    motion = Prescribed(lambda t: (amp * math.sin(omega * t), 0.0, 0.0),
                        lambda t: (amp * omega * math.cos(omega * t), 0.0, 0.0))
    body = Body(Circle(0.5 * d), motion, "cylinder")
    flow = ViscousFlow(g, Boundaries(Wall(True), Wall(True), Wall(True), Wall(True)),
                       FluidParams(nu=nu, density=1.0, reference_speed=amp * omega, compile=compile, eps=eps,
                                   slip_compensation=slip_compensation, max_dt=1.0 / (f_hz * 200)), [body])
    ts, fx = [], []
    while flow.time < periods / f_hz:
        flow.step()
        ts.append(flow.time)
        fx.append(body.load.fx)
    t, fx = np.asarray(ts), np.asarray(fx)
    keep = t > 1.0 / f_hz
    acc = -amp * omega**2 * np.sin(omega * t[keep])
    vel = amp * omega * np.cos(omega * t[keep])
    coef, *_ = np.linalg.lstsq(np.stack([acc, vel], 1), fx[keep], rcond=None)
    cm = -coef[0] / (flow.fluid.density * math.pi * d * d / 4)
    return float(cm), stokes_wang_cm(beta)


def free_cylinder(cells_per_d: float, mass_ratio: float = 1.0, reduced_velocity: float = 5.0, damping_ratio: float = 0.0,
                  re: float = 100.0, duration_d: float = 200.0, width_d: float = 16.0, dtype=torch.float32,
                  compile: bool = False, progress=None, eps: float = FluidParams.eps, slip_compensation: bool = FluidParams.slip_compensation):
    """A cylinder free across the stream on a spring at Re 100 (eq. 6.3; ``eps`` and ``slip_compensation``
    as in FluidParams); returns (flow, body, Series)."""
    dx = 1.0 / cells_per_d
    nx, ny = pow2_multiple(2 * width_d * cells_per_d), pow2_multiple(width_d * cells_per_d)
    g = Grid(nx, ny, dx, origin=(-0.5 * width_d, -0.5 * ny * dx), dtype=dtype)
    motion = TransverseSpring.reduced(mass_ratio, damping_ratio, reduced_velocity, 1.0, 1.0, density=1.0)
    body = Body(Circle(0.5), motion, "cylinder")

    def init(x, y):
        return torch.ones_like(x), 0.1 * torch.exp(-((x - 1.5) ** 2 + (y - 0.3) ** 2))

    f = ViscousFlow(g, Boundaries(Inflow(1.0), ConvectiveOutflow(), Wall(True), Wall(True)),
                    FluidParams(nu=1.0 / re, density=1.0, compile=compile, eps=eps,
                                slip_compensation=slip_compensation), [body], initial=init)
    return f, body, _record(f, body, 1.0, 1.0, duration_d, progress)
