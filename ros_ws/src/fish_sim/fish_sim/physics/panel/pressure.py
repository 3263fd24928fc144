"""Surface pressure from the unsteady Bernoulli equation, forces and moments, and field sampling.

At body-fixed surface points (eq. 1 of :mod:`flow`)

    p - p_inf = rho [ -d(phi)/dt|_body - |w|^2/2 + |v_b|^2/2 - v_b . U_inf + |U_inf|^2/2 ] + c(t),

with phi the surface path potential.  Its time derivative is split into the Kirchhoff part
sum_k dV_k/dt phi_k (exact, from the body acceleration) and a backward difference of the rest.  For a
body of an implicit group (:attr:`PanelFlow.implicit_groups`) the Kirchhoff part is that of the whole
group in the present configuration, sum_j Phi_bj dV_j/dt, so that the added mass between the bodies of
one mechanism is on the left-hand side of the dynamics instead of lagged one step in the rest.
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
    # (j, Phi_bj (N, 3)) of body b's implicit group, or None: the isolated Kirchhoff potentials of b alone
    unit_phi: list | None = None


def body_loads(flow: PanelFlow, b: int, dt: float | None) -> BodyLoads:
    """Rest pressure and rest force of body ``b`` for the current solve (time difference over ``dt``)."""
    body = flow.bodies[b]
    ops = body.ops
    rho = flow.params.density
    s: Surface = flow.surfaces[b]
    kin: Kinematics = flow.kin[b]
    V = kin.velocity
    unit = flow.unit_phi.get(b)
    # the same potentials (present configuration) at both time levels, so their change in time stays in
    # the rest: d(Phi V)/dt = Phi dV/dt + (dPhi/dt) V
    pairs = [(ops.kirchhoff_phi, b)] if unit is None else [(phi_j, j) for j, phi_j in unit]
    phir = s.phi - sum(phi_j @ flow.kin[j].velocity for phi_j, j in pairs)
    if flow.prev_surfaces is not None and dt:
        phir_old = flow.prev_surfaces[b].phi - sum(phi_j @ flow.prev_kin[j].velocity for phi_j, j in pairs)
        dphir = (phir - phir_old) / dt
    else:
        dphir = np.zeros_like(phir)
    vb = s.v_body
    U = flow.U
    pk = np.einsum("a,iab,b->i", V, ops.quad_pressure, V)
    pr = -dphir - 0.5 * s.w_t**2 + 0.5 * (vb * vb).sum(axis=1) - vb @ U - pk
    f = -(ops.ngen * (pr * body.outline.length)[:, None]).sum(axis=0)
    return BodyLoads(rho * f, rho * pr, rho * pk, unit)


def surface_pressure(flow: PanelFlow, b: int, loads: BodyLoads, accels, offset: float = 0.0) -> np.ndarray:
    """Full surface pressure (N,) in Pa relative to p_inf on body ``b``, for the body-frame accelerations
    ``accels`` (one (3,) array per body)."""
    ops = flow.bodies[b].ops
    rho = flow.params.density
    U = flow.U
    if loads.unit_phi is None:
        kirchhoff = ops.kirchhoff_phi @ accels[b]
    else:
        kirchhoff = sum(phi_j @ accels[j] for j, phi_j in loads.unit_phi)
    return loads.p_rest + loads.p_kquad - rho * kirchhoff + 0.5 * rho * (U @ U) + offset


def pressure_loads(flow: PanelFlow, b: int, p: np.ndarray) -> np.ndarray:
    """Body-frame force (Fx, Fy) and moment about the body origin from surface pressure ``p``."""
    o = flow.bodies[b].outline
    return -(flow.bodies[b].ops.ngen * (p * o.length)[:, None]).sum(axis=0)


def _wrap(a):
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def dphi_dt(flow: PanelFlow, points: np.ndarray, dt: float | None) -> np.ndarray:
    """Rate of the disturbance potential d(phi)/dt (m^2/s^2) at fixed world points.

    Sum over the singularities: source strengths changing (backward difference over ``dt``), bodies
    moving (-v_b(x) . u_body(x)), blobs moving (-dx_k/dt . u_k(x)), and the circulation moved from each
    body onto its new shed panels, whose potential is single-valued because bound and shed parts pair
    up: each bound element is joined by a cut through the body to the edge and on along the shed panel
    (sums of wrapped angles).
    """
    from .flow import _body_velocity_at
    from .influence import panel_potentials, panel_velocity

    points = np.atleast_2d(np.asarray(points, float))
    out = np.zeros(len(points))
    w = flow.wake
    delta = w.cores
    if len(w):
        uk = flow.velocity(w.positions)
        dx = points[:, 0, None] - w.positions[None, :, 0]
        dy = points[:, 1, None] - w.positions[None, :, 1]
        f = (w.gammas / (2 * np.pi))[None, :] / (dx * dx + dy * dy + (delta * delta)[None, :])
        out -= (f * (-uk[None, :, 0] * dy + uk[None, :, 1] * dx)).sum(axis=1)
    start, _, t, length = flow._panels
    off = flow._offsets
    for b, (body, s, k) in enumerate(zip(flow.bodies, flow.surfaces, flow.kin)):
        sl = slice(off[b], off[b + 1])
        st_, t_, l_ = start[sl], t[sl], length[sl]
        shape = body.outline.vortex_shape
        u_body = panel_velocity(points, st_, t_, l_, s.sigma, s.gamma * shape)
        out -= (_body_velocity_at(points, k.pose, k.velocity) * u_body).sum(axis=1)
        if flow.prev_surfaces is None or not dt:
            continue
        S, R = panel_potentials(points, st_, t_, l_)
        out += S @ ((s.sigma - flow.prev_surfaces[b].sigma) / dt)
        sheds = [sh for sh in flow._shed if sh["body"] == b]
        if not sheds:
            continue
        L = body.outline.vortex_weight
        cj = s.mid
        thj = np.arctan2(points[:, 1, None] - cj[None, :, 1], points[:, 0, None] - cj[None, :, 0])
        for sh in sheds:
            rate = sh["gamma"] / dt
            _, Rs = panel_potentials(points, sh["start"][None], sh["dir"][None], np.array([sh["length"]]))
            cs = 0.5 * (sh["start"] + sh["end"])
            ths = np.arctan2(points[:, 1] - cs[1], points[:, 0] - cs[0])
            te = sh["start"]
            tht = np.arctan2(points[:, 1] - te[1], points[:, 0] - te[0])
            # cut from each bound element to the edge (inside the body) and on along the shed panel
            pair = (_wrap(tht[:, None] - thj) * (shape * l_ / L)[None, :]).sum(axis=1) / (2 * np.pi)
            pair += _wrap(ths - tht) / (2 * np.pi)
            out += rate * (Rs[:, 0] / sh["length"] - (R @ shape) / L + pair)
    return out


def field(flow: PanelFlow, points: np.ndarray, dt: float | None) -> tuple[np.ndarray, np.ndarray]:
    """Velocity (P, 2) in m/s and pressure (P,) in Pa relative to the far-field pressure at world points,
    from the Euler equation for the irrotational flow outside the bodies and blob cores."""
    points = np.atleast_2d(np.asarray(points, float))
    if points.ndim != 2 or points.shape[1] != 2:
        raise ValueError(f"points must have shape (P, 2), got {points.shape}")
    if not np.all(np.isfinite(points)):
        raise ValueError("points must be finite")
    rho = flow.params.density
    U = flow.U
    u = np.empty((len(points), 2))
    p = np.empty(len(points))
    chunk = 4096  # bounds the (P, N) work arrays for large sampling grids
    for k in range(0, len(points), chunk):
        pts = points[k:k + chunk]
        uk = flow.velocity(pts)
        u[k:k + chunk] = uk
        p[k:k + chunk] = 0.5 * rho * (U @ U - (uk * uk).sum(axis=1)) - rho * dphi_dt(flow, pts, dt)
    return u, p


def reference_panel(outline) -> int:
    """Panel whose pressure fixes the uniform c(t): the one at the most forward point (leading edge)."""
    return int(np.argmax(outline.mid[:, 0]))


def pressure_offset(flow: PanelFlow, b: int, p_surface: np.ndarray, dt: float | None) -> float:
    """c(t) that makes body b's surface pressure absolute (relative to p_inf): field pressure just outside
    the reference panel minus the surface value there."""
    i = reference_panel(flow.bodies[b].outline)
    s = flow.surfaces[b]
    scale = float(s.length.min())
    x = s.mid[i] + 1e-6 * scale * s.normal[i]
    _, p = field(flow, x[None], dt)
    return float(p[0] - p_surface[i])
