"""Velocity influence of constant-strength source and vortex panels and of regularized vortex blobs.

Units: unit strength (m/s for panel densities, m^2/s for blob circulations) gives velocity in m/s.
Vortex strength is positive counter-clockwise.  In a panel's local frame (x along the panel from its
start, y to the left) a unit source panel of length l induces (Katz & Plotkin, eq. 10.21-10.22)
    u = ln(r1^2 / r2^2) / (4 pi),   v = (theta2 - theta1) / (2 pi),
and a unit vortex panel induces the same vector turned by +90 degrees, (-v, u).  At a panel's own
midpoint the value is the limit from the outside (the side of the outward normal, local y < 0).

Each influence has a plain loop reference (``*_reference``) and a vectorised fast path; the tests check
that they agree.  Blobs use the Krasny kernel u = Gamma (-dy, dx) / (2 pi (r^2 + delta^2)).
"""

from __future__ import annotations

import math

import numpy as np

_INV2PI = 1.0 / (2.0 * math.pi)
_INV4PI = 1.0 / (4.0 * math.pi)


def panel_influence_reference(points, start, end, self_index=None):
    """Loop reference: velocities (P, N, 2) at ``points`` from unit source and unit vortex panels.

    ``self_index[p]`` is the panel whose midpoint ``points[p]`` is (or -1); returns (source, vortex).
    """
    points = np.asarray(points, float)
    P, N = len(points), len(start)
    src = np.zeros((P, N, 2))
    vor = np.zeros((P, N, 2))
    for p in range(P):
        for j in range(N):
            ax, ay = start[j]
            dx_, dy_ = end[j][0] - ax, end[j][1] - ay
            ln = math.hypot(dx_, dy_)
            tx, ty = dx_ / ln, dy_ / ln
            rx, ry = points[p][0] - ax, points[p][1] - ay
            x = rx * tx + ry * ty
            y = -rx * ty + ry * tx
            if self_index is not None and self_index[p] == j:
                u_l, v_l = 0.0, -0.5
            else:
                r1 = x * x + y * y
                r2 = (x - ln) ** 2 + y * y
                u_l = _INV4PI * math.log(r1 / r2)
                v_l = _INV2PI * (math.atan2(y, x - ln) - math.atan2(y, x))
                # the two atan2 branches differ by 2 pi when the point lies behind the panel start
                if v_l > 0.5:
                    v_l -= 1.0
                elif v_l < -0.5:
                    v_l += 1.0
            src[p, j] = (u_l * tx - v_l * ty, u_l * ty + v_l * tx)
            vor[p, j] = (-v_l * tx - u_l * ty, -v_l * ty + u_l * tx)
    return src, vor


def panel_influence(points, start, end, tangent, length, self_index=None):
    """Vectorised velocities (P, N, 2) at ``points`` from unit source and unit vortex panels.

    Same conventions as :func:`panel_influence_reference`; returns (source, vortex).
    """
    rx = points[:, 0, None] - start[None, :, 0]
    ry = points[:, 1, None] - start[None, :, 1]
    tx = tangent[None, :, 0]
    ty = tangent[None, :, 1]
    x = rx * tx + ry * ty
    y = ry * tx - rx * ty
    xl = x - length[None, :]
    r1 = x * x + y * y
    r2 = xl * xl + y * y
    with np.errstate(divide="ignore", invalid="ignore"):
        u_l = _INV4PI * np.log(r1 / r2)
    v_l = _INV2PI * np.arctan2(y * length[None, :], x * xl + y * y)
    if self_index is not None:
        rows = np.nonzero(self_index >= 0)[0]
        cols = self_index[rows]
        u_l[rows, cols] = 0.0
        v_l[rows, cols] = -0.5
    src = np.stack([u_l * tx - v_l * ty, u_l * ty + v_l * tx], axis=-1)
    vor = np.stack([-v_l * tx - u_l * ty, -v_l * ty + u_l * tx], axis=-1)
    return src, vor


def panel_normal_tangential(points, normals, tangents, start, end, tangent, length, self_index=None):
    """Normal and tangential components at ``points`` (P) of unit source and vortex panels (N).

    Returns (src_n, src_t, vor_n, vor_t), each (P, N).  Because a vortex panel's velocity is the source
    velocity turned by +90 degrees, only the source field is evaluated.
    """
    src, _ = panel_influence(points, start, end, tangent, length, self_index)
    sx, sy = src[..., 0], src[..., 1]
    nx, ny = normals[:, 0, None], normals[:, 1, None]
    txp, typ = tangents[:, 0, None], tangents[:, 1, None]
    src_n = sx * nx + sy * ny
    src_t = sx * txp + sy * typ
    # vortex velocity = (-sy, sx)
    vor_n = -sy * nx + sx * ny
    vor_t = -sy * txp + sx * typ
    return src_n, src_t, vor_n, vor_t


def blob_velocity_reference(points, positions, gammas, delta):
    """Loop reference: velocity (P, 2) at ``points`` induced by vortex blobs (positions (M, 2), gammas (M,),
    core radii ``delta``, a scalar or (M,))."""
    points = np.asarray(points, float)
    out = np.zeros((len(points), 2))
    d2 = np.broadcast_to(np.asarray(delta, float) ** 2, (len(positions),))
    for p in range(len(points)):
        for k in range(len(positions)):
            dx = points[p][0] - positions[k][0]
            dy = points[p][1] - positions[k][1]
            f = gammas[k] * _INV2PI / (dx * dx + dy * dy + d2[k])
            out[p, 0] -= f * dy
            out[p, 1] += f * dx
    return out


def blob_velocity(points, positions, gammas, delta):
    """Vectorised velocity (P, 2) at ``points`` induced by vortex blobs with core radii ``delta`` (m, a
    scalar or (M,))."""
    if len(positions) == 0 or len(points) == 0:
        return np.zeros((len(points), 2))
    px, py = points[:, 0], points[:, 1]
    qx, qy = positions[:, 0], positions[:, 1]
    dx = px[:, None] - qx[None, :]
    dy = py[:, None] - qy[None, :]
    d2 = np.asarray(delta, float) ** 2
    inv = 1.0 / (dx * dx + dy * dy + (d2[None, :] if d2.ndim else d2))
    # sum_k g_k (-dy, dx) inv = (-(y s0 - sy), x s0 - sx) with matrix-vector products only
    g = gammas * _INV2PI
    s0 = inv @ g
    sx = inv @ (g * qx)
    sy = inv @ (g * qy)
    return np.column_stack([sy - py * s0, px * s0 - sx])


def panel_velocity(points, start, tangent, length, sigma, gamma):
    """Vectorised velocity (P, 2) at ``points`` of panels with source densities ``sigma`` (N,) and vortex
    densities ``gamma`` (N,), without forming the (P, N, 2) unit-influence arrays."""
    rx = points[:, 0, None] - start[None, :, 0]
    ry = points[:, 1, None] - start[None, :, 1]
    tx = tangent[:, 0]
    ty = tangent[:, 1]
    x = rx * tx[None, :] + ry * ty[None, :]
    y = ry * tx[None, :] - rx * ty[None, :]
    xl = x - length[None, :]
    yy = y * y
    u_l = np.log((x * x + yy) / (xl * xl + yy))
    v_l = np.arctan2(y * length[None, :], x * xl + yy)
    # source: u_l t + v_l e_y ; vortex: -v_l t + u_l e_y ; e_y = (-t_y, t_x)
    a = sigma * tx - gamma * ty
    b = sigma * ty + gamma * tx
    vx = _INV4PI * (u_l @ a) - _INV2PI * (v_l @ b)
    vy = _INV4PI * (u_l @ b) + _INV2PI * (v_l @ a)
    return np.column_stack([vx, vy])


def panel_potentials(points, start, tangent, length):
    """Potentials (P, N) at ``points`` of unit source panels and the single-valued remainder of unit vortex
    panels: (source, vortex_remainder).

    Source: (1/4 pi) [x ln r1^2 - (x - l) ln r2^2 - 2 l + 2 y (theta2 - theta1)].
    Vortex (counter-clockwise): (1/2 pi) [x theta1 - (x - l) theta2 + (y/2) ln(r1^2/r2^2)] minus the potential
    l theta_c / (2 pi) of a point vortex of the same circulation at the panel centre; with the angles of both
    measured from the panel direction the remainder is single-valued off the panel itself.
    """
    rx = points[:, 0, None] - start[None, :, 0]
    ry = points[:, 1, None] - start[None, :, 1]
    tx, ty = tangent[None, :, 0], tangent[None, :, 1]
    ln = length[None, :]
    x = rx * tx + ry * ty
    y = ry * tx - rx * ty
    xl = x - ln
    r1 = x * x + y * y
    r2 = xl * xl + y * y
    with np.errstate(divide="ignore", invalid="ignore"):
        l1 = np.where(r1 > 0, np.log(r1), 0.0)
        l2 = np.where(r2 > 0, np.log(r2), 0.0)
    th1 = np.arctan2(y, x)
    th2 = np.arctan2(y, xl)
    thc = np.arctan2(y, x - 0.5 * ln)
    src = _INV4PI * (x * l1 - xl * l2 - 2.0 * ln + 2.0 * y * (th2 - th1))
    vor = _INV2PI * (x * th1 - xl * th2 + 0.5 * y * (l1 - l2) - ln * thc)
    return src, vor


def panel_potentials_reference(points, start, end, n_gauss: int = 64):
    """Gauss-quadrature reference for :func:`panel_potentials` (points off the panels)."""
    xg, wg = np.polynomial.legendre.leggauss(n_gauss)
    P, N = len(points), len(start)
    src = np.zeros((P, N))
    vor = np.zeros((P, N))
    for j in range(N):
        a, b = np.asarray(start[j]), np.asarray(end[j])
        ln = math.hypot(*(b - a))
        t = (b - a) / ln
        c = 0.5 * (a + b)
        for p in range(P):
            tot_s = 0.0
            tot_v = 0.0
            for xi, wi in zip(xg, wg):
                s = a + 0.5 * (xi + 1.0) * (b - a)
                d = points[p] - s
                tot_s += wi * 0.5 * math.log(d[0] ** 2 + d[1] ** 2)
                # angle of d and of (point - centre), both measured from the panel direction
                ang = math.atan2(-d[0] * t[1] + d[1] * t[0], d[0] * t[0] + d[1] * t[1])
                dc = points[p] - c
                angc = math.atan2(-dc[0] * t[1] + dc[1] * t[0], dc[0] * t[0] + dc[1] * t[1])
                tot_v += wi * (ang - angc)
            src[p, j] = tot_s * 0.5 * ln * _INV2PI
            vor[p, j] = tot_v * 0.5 * ln * _INV2PI
    return src, vor
