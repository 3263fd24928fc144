"""Fields at arbitrary points: bilinear interpolation of pressure, velocity and vorticity.

Each staggered field is interpolated on its own lattice (cell centres for p, x-faces for u, y-faces for
v, cell corners for the vorticity ω = ∂v/∂x - ∂u/∂y), points clamped to the padded grid.
"""

from __future__ import annotations

import torch

from .grid import G, Grid

# index offset of each lattice: x = x0 + (i - offset) dx
_OFFSETS = {"cell": (1.5, 1.5), "u": (2.0, 1.5), "v": (1.5, 2.0), "corner": (2.0, 2.0)}


def interpolate(field: torch.Tensor, grid: Grid, x: torch.Tensor, y: torch.Tensor, where: str) -> torch.Tensor:
    """Bilinear interpolation of a padded field on lattice ``where`` at world points (x, y) [m]."""
    ox, oy = _OFFSETS[where]
    fi = (torch.as_tensor(x, dtype=torch.float64, device=field.device) - grid.origin[0]) / grid.dx + ox
    fj = (torch.as_tensor(y, dtype=torch.float64, device=field.device) - grid.origin[1]) / grid.dx + oy
    fi = fi.clamp(0.0, field.shape[0] - 1.000001)
    fj = fj.clamp(0.0, field.shape[1] - 1.000001)
    i0, j0 = fi.floor().long(), fj.floor().long()
    a, b = (fi - i0).to(field.dtype), (fj - j0).to(field.dtype)
    f00, f10 = field[i0, j0], field[i0 + 1, j0]
    f01, f11 = field[i0, j0 + 1], field[i0 + 1, j0 + 1]
    return (1 - a) * (1 - b) * f00 + a * (1 - b) * f10 + (1 - a) * b * f01 + a * b * f11


def vorticity(u: torch.Tensor, v: torch.Tensor, dx: float) -> torch.Tensor:
    """ω = ∂v/∂x - ∂u/∂y [1/s] at the cell corners (padded shape; ω[i, j] at the lower-left corner of cell i, j)."""
    w = torch.zeros_like(u)
    w[1:, 1:] = ((v[1:, 1:] - v[:-1, 1:]) - (u[1:, 1:] - u[1:, :-1])) / dx
    return w


def cell_centred(u: torch.Tensor, v: torch.Tensor, grid: Grid):
    """Velocity components averaged to the interior cell centres, shape (nx, ny) each [m/s]."""
    nx, ny = grid.nx, grid.ny
    uc = 0.5 * (u[G:nx + G, G:ny + G] + u[G + 1:nx + G + 1, G:ny + G])
    vc = 0.5 * (v[G:nx + G, G:ny + G] + v[G:nx + G, G + 1:ny + G + 1])
    return uc, vc
