"""Surface pressure from the unsteady Bernoulli equation, forces and moments, and field sampling.

At body-fixed surface points (eq. 1 of :mod:`flow`)

    p - p_inf = rho [ -d(phi)/dt|_body - |w|^2/2 + |v_b|^2/2 - v_b . U_inf + |U_inf|^2/2 ] + c(t),

with phi the surface path potential.  Its time derivative is split into the Kirchhoff part
sum_j dV_j/dt phi_j (exact, from the body acceleration) and a backward difference of the rest.
Forces and moments are -closed-integral(p n ds) and -closed-integral(p (r x n) ds) about the body
origin (N/m, N m/m), in the body frame.  The uniform c(t) (the unknown potential of the path's starting
point) does not change forces; for absolute pressures it is fixed by matching the field pressure just
outside the leading-edge panel, where the field value comes from the Euler equation,

    p(x) = p_inf + rho (|U_inf|^2 - |u(x)|^2)/2 - rho d(phi)/dt(x),

with d(phi)/dt(x) at a fixed field point the sum over all singularities of their rate terms (see
:meth:`FieldSampler.dphi_dt`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .flow import Kinematics, PanelFlow, Surface


@dataclass
class BodyLoads:
    """Pressure-derived loads of one body: rest force (for the dynamics), total force, pressures."""

    f_rest: np.ndarray  # (3,) body frame: Fx, Fy (N/m), Mz (N m/m) without added-mass and Kirchhoff-quadratic parts
    p_rest: np.ndarray  # (N,) Pa, the matching pressure
    p_kquad: np.ndarray  # (N,) Pa, Kirchhoff self-quadratic pressure


def body_loads(flow: PanelFlow, b: int, dt: float | None) -> BodyLoads:
    """Rest pressure and rest force of body ``b`` for the current solve (time difference over ``dt``)."""
    body = flow.bodies[b]
    ops = body.ops
    rho = flow.params.density
    s: Surface = flow.surfaces[b]
    kin: Kinematics = flow.kin[b]
    V = kin.velocity
    phir = s.phi - ops.kirchhoff_phi @ V
    if flow.prev_surfaces is not None and dt:
        Vo = flow.prev_kin[b].velocity
        phir_old = flow.prev_surfaces[b].phi - ops.kirchhoff_phi @ Vo
        dphir = (phir - phir_old) / dt
    else:
        dphir = np.zeros_like(phir)
    vb = s.v_body
    U = flow.U
    pk = np.einsum("a,iab,b->i", V, ops.quad_pressure, V)
    pr = -dphir - 0.5 * s.w_t**2 + 0.5 * (vb * vb).sum(axis=1) - vb @ U - pk
    f = -(ops.ngen * (pr * body.outline.length)[:, None]).sum(axis=0)
    return BodyLoads(rho * f, rho * pr, rho * pk)


def surface_pressure(flow: PanelFlow, b: int, loads: BodyLoads, accel: np.ndarray, offset: float = 0.0) -> np.ndarray:
    """Full surface pressure (N,) in Pa relative to p_inf, for body-frame acceleration ``accel``."""
    ops = flow.bodies[b].ops
    rho = flow.params.density
    U = flow.U
    return loads.p_rest + loads.p_kquad - rho * (ops.kirchhoff_phi @ accel) + 0.5 * rho * (U @ U) + offset


def pressure_loads(flow: PanelFlow, b: int, p: np.ndarray) -> np.ndarray:
    """Body-frame force (Fx, Fy) and moment about the body origin from surface pressure ``p``."""
    o = flow.bodies[b].outline
    return -(flow.bodies[b].ops.ngen * (p * o.length)[:, None]).sum(axis=0)
