"""Kirchhoff unit-velocity potentials and the added-mass matrix of an isolated body.

For body-frame rigid velocity components V = (u, v, omega) the no-circulation disturbance potential is
phi = sum_j V_j phi_j with d(phi_j)/dn = n_j, n_3 = x n_y - y n_x (body frame, origin at the body
origin).  The added-mass matrix is M_a[i, j] = -rho * closed-integral(phi_j n_i ds) (kg/m, kg, kg m),
symmetrised.

Two surface potentials are kept.  ``kirchhoff_phi`` is the path integral of the tangential velocity of
the source-panel solution from panel 0, the same operator that gives the flow's surface potential
(§2.3.2), so that phi - V . phi_K has no Kirchhoff part.  The added-mass matrix itself comes from
Green's third identity on the surface, (1/2 + D) phi_j = S n_j with constant-strength doublet (D) and
source (S) panel influences, which converges at second order in the panel size for all three motions;
the path integral converges at first order for rotation (ellipse m66: -2.3 % at 128 panels against
-0.06 %).  ``added_mass_path`` keeps the path-integral matrix for comparison.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .geometry import Outline
from .influence import panel_normal_tangential, panel_potentials


def path_potential(ut: np.ndarray, length: np.ndarray) -> np.ndarray:
    """Surface potential (m^2/s) at panel midpoints from tangential velocity ``ut`` (N, ...) by the
    trapezoidal path integral from panel 0 along the outline (panel 0 has potential 0)."""
    f = ut * (length if ut.ndim == 1 else length[:, None])
    out = np.zeros_like(f)
    out[1:] = np.cumsum(0.5 * (f[:-1] + f[1:]), axis=0)
    return out


def generalized_normals(outline: Outline) -> np.ndarray:
    """(N, 3) body-frame generalized normals (n_x, n_y, x n_y - y n_x) at the panel midpoints."""
    m, n = outline.mid, outline.normal
    return np.column_stack([n[:, 0], n[:, 1], m[:, 0] * n[:, 1] - m[:, 1] * n[:, 0]])


@dataclass(frozen=True)
class BodyOperators:
    """Body-frame influence matrices and Kirchhoff data of one outline, constant for a rigid body."""

    src_n: np.ndarray  # (N, N) normal velocity at midpoints per unit source density
    src_t: np.ndarray  # (N, N) tangential velocity per unit source density
    vor_n: np.ndarray  # (N,) normal velocity per unit vortex strength (density gamma * vortex_shape)
    vor_t: np.ndarray  # (N,)
    lu: tuple  # LU factors of src_n
    ngen: np.ndarray  # (N, 3) generalized normals
    kirchhoff_ut: np.ndarray  # (N, 3) tangential velocity of the unit Kirchhoff flows
    kirchhoff_phi: np.ndarray  # (N, 3) unit Kirchhoff potentials (path integral from panel 0)
    added_mass: np.ndarray  # (3, 3) for fluid density 1, from Green's identity
    added_mass_path: np.ndarray  # (3, 3) from the path-integral potentials
    quad_pressure: np.ndarray  # (N, 3, 3): p_i / rho = V^T Q_i V, the Kirchhoff self-quadratic pressure


def body_operators(outline: Outline) -> BodyOperators:
    """Build the constant body-frame operators of ``outline`` (fluid density 1)."""
    N = outline.n_panels
    idx = np.arange(N)
    sn, st, vn, vt = panel_normal_tangential(
        outline.mid, outline.normal, outline.tangent, outline.start, outline.end, outline.tangent, outline.length, idx
    )
    lu = sla.lu_factor(sn)
    ng = generalized_normals(outline)
    sig = sla.lu_solve(lu, ng)
    ut = st @ sig
    phi = path_potential(ut, outline.length)
    w = ng * outline.length[:, None]
    ma_path = -(w.T @ phi)
    ma_path = 0.5 * (ma_path + ma_path.T)
    ma = -(w.T @ green_potentials(outline, ng))
    ma = 0.5 * (ma + ma.T)
    # pressure/rho of the Kirchhoff self-quadratic part: -1/2 |grad phi_K|^2 + v_b . grad phi_K with
    # grad phi_K . n = v_b . n = sum V_j n_j and grad phi_K . t = sum V_j ut_j; v_b . t = sum V_j tb_j
    tg = outline.tangent
    m = outline.mid
    tb = np.column_stack([tg[:, 0], tg[:, 1], m[:, 0] * tg[:, 1] - m[:, 1] * tg[:, 0]])
    # p_i = V^T Q_i V with Q_i = -1/2 (ng ng^T + ut ut^T) + (ng ng^T + tb ut^T) sym
    q = -0.5 * (np.einsum("ia,ib->iab", ng, ng) + np.einsum("ia,ib->iab", ut, ut))
    q += np.einsum("ia,ib->iab", ng, ng) + 0.5 * (np.einsum("ia,ib->iab", tb, ut) + np.einsum("ia,ib->iab", ut, tb))
    return BodyOperators(sn, st, vn @ outline.vortex_shape, vt @ outline.vortex_shape, lu, ng, ut, phi, ma, ma_path,
                         q)


def green_potentials(outline: Outline, dphi_dn: np.ndarray) -> np.ndarray:
    """Surface potentials at the panel midpoints of exterior flows with normal derivatives ``dphi_dn``
    (N, k), from Green's third identity (1/2 + D) phi = S dphi/dn (constant panels, midpoint collocation)."""
    N = outline.n_panels
    S, _ = panel_potentials(outline.mid, outline.start, outline.tangent, outline.length)
    rx = outline.mid[:, 0, None] - outline.start[None, :, 0]
    ry = outline.mid[:, 1, None] - outline.start[None, :, 1]
    tx, ty = outline.tangent[None, :, 0], outline.tangent[None, :, 1]
    ln = outline.length[None, :]
    x = rx * tx + ry * ty
    y = ry * tx - rx * ty
    D = np.arctan2(y * ln, x * (x - ln) + y * y) / (2 * np.pi)
    np.fill_diagonal(D, 0.0)  # a flat panel does not see itself
    return np.linalg.solve(0.5 * np.eye(N) + D, S @ dphi_dn)


def kirchhoff_coriolis(mass: np.ndarray, vel: np.ndarray) -> np.ndarray:
    """C(V) of the Kirchhoff equations M dV/dt + C(V) = F in the body frame (N, N, N m per metre).

    With P = M V: C = (-omega P_y, omega P_x, u P_y - v P_x).
    """
    p = mass @ vel
    u, v, w = vel
    return np.array([-w * p[1], w * p[0], u * p[1] - v * p[0]])


def group_added_mass(unit_phi: list[list[np.ndarray]], ngen: list[np.ndarray], length: list[np.ndarray]) -> np.ndarray:
    """Added-mass matrix (3n, 3n) of n bodies moving together, for fluid density 1.

    Block (b, j) is M_a,bj = -closed-integral over body b of Phi_bj n_b ds: the load on body b (its frame)
    per unit body-frame acceleration of body j, from ``unit_phi[b][j]`` (N_b, 3) of
    :meth:`PanelFlow.unit_potentials`, body b's generalized normals ``ngen[b]`` and panel lengths.  The
    diagonal blocks are the isolated bodies' path-integral matrices when the bodies are far apart, the
    off-diagonal ones the interaction; the exact matrix is symmetric, and the result is symmetrised.
    """
    n = len(unit_phi)
    out = np.zeros((3 * n, 3 * n))
    for b in range(n):
        w = ngen[b] * length[b][:, None]
        for j in range(n):
            out[3 * b:3 * b + 3, 3 * j:3 * j + 3] = -(w.T @ unit_phi[b][j])
    return 0.5 * (out + out.T)
