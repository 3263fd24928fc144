"""Momentum right-hand side: limited QUICK convection and central diffusion in flux form.

For each velocity component f (u or v) and each direction j, the flux through the lower j-face of f's
control volume is

    Φ_j = a_j q_j(f) - ν (f[I] - f[I - δj]) / Δx,

with a_j the advecting velocity interpolated to that face and q_j the face value of f from the QUICK
interpolation, upwinded by the sign of a_j and limited by medians so that it never leaves the range of
its neighbours (bounded, second order where the field is smooth; the limiter of Lily Pad and WaterLily).
The right-hand side is r = -Σ_j (Φ_j[I + δj] - Φ_j[I]) / Δx, i.e. -∇·(f u) + ν ∇²f [m/s²].

Everything is whole-array tensor slicing, so the same code runs on CPU and CUDA, eagerly (the reference)
or through ``torch.compile`` (solver.py's fast path).
"""

from __future__ import annotations

import torch

from .grid import G


def median(a: torch.Tensor, b: torch.Tensor, c: torch.Tensor) -> torch.Tensor:
    """Element-wise median of three tensors."""
    return torch.maximum(torch.minimum(a, b), torch.minimum(torch.maximum(a, b), c))


def quick(up: torch.Tensor, c: torch.Tensor, d: torch.Tensor) -> torch.Tensor:
    """Limited QUICK face value between c (upwind cell) and d (downwind), up the cell before c."""
    return median((5.0 * c + 2.0 * d - up) / 6.0, c, median(10.0 * c - 9.0 * up, c, d))


def _flux(f: torch.Tensor, adv: torch.Tensor, comp: int, j: int, nu_dx: float, nx: int, ny: int) -> torch.Tensor:
    """Φ_j on the lower j-faces of the control volumes of component ``comp`` stored in f.

    Rows along j cover interior indices plus one (so that the difference gives every interior face);
    the other direction covers the interior.  ``adv`` is the velocity component along j.
    """
    ej = (1, 0) if j == 0 else (0, 1)
    ec = (1, 0) if comp == 0 else (0, 1)
    lo = (G, G)
    hi = (nx + G + ej[0], ny + G + ej[1])

    def at(a, ox, oy):
        return a[lo[0] + ox:hi[0] + ox, lo[1] + oy:hi[1] + oy]

    a = 0.5 * (at(adv, -ec[0], -ec[1]) + at(adv, 0, 0))
    c0 = at(f, 0, 0)
    m1 = at(f, -ej[0], -ej[1])
    m2 = at(f, -2 * ej[0], -2 * ej[1])
    p1 = at(f, ej[0], ej[1])
    q_pos = quick(m2, m1, c0)
    q_neg = quick(p1, c0, m1)
    return a.clamp(min=0.0) * q_pos + a.clamp(max=0.0) * q_neg - nu_dx * (c0 - m1)


def momentum_rhs(u: torch.Tensor, v: torch.Tensor, nu: float, dx: float, nx: int, ny: int):
    """-∇·(u u) + ν ∇²u for both components [m/s²], on the padded shape (zero outside the interior)."""
    nu_dx = nu / dx
    out = []
    for comp, f in ((0, u), (1, v)):
        r = torch.zeros_like(f)
        fx = _flux(f, u, comp, 0, nu_dx, nx, ny)
        fy = _flux(f, v, comp, 1, nu_dx, nx, ny)
        r[G:nx + G, G:ny + G] = ((fx[:-1] - fx[1:]) + (fy[:, :-1] - fy[:, 1:])) / dx
        out.append(r)
    return out[0], out[1]
