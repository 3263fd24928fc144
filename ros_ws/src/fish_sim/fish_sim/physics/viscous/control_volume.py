"""The fluid load on a body from a momentum balance over a box of fluid around it.

Newton's law for the fluid in a control volume V with surface S that encloses one body gives the force
and moment the fluid exerts on the body:

    F = -d/dt ∫_V ρ μ0 u dA + ∮_S (-p n + τ·n - ρ u (u·n)) ds,          τ = ρν (∇u + ∇uᵀ),
    M = -d/dt ∫_V ρ μ0 r×u dA + ∮_S r×(-p n + τ·n - ρ u (u·n)) ds,      r = x - x_origin,

μ0 the BDIM fluid fraction (so the body's own interior, which moves with the body, is not fluid).  The
surface lies in the fluid, away from the kernel's smeared band, so the load comes from the resolved flow
alone, as in a body-fitted code; integrating the smeared wall stress over the band instead overestimates
the viscous force at the resolutions a CPU affords (8 % on the Schäfer-Turek 2D-1 drag at 20 cells per
diameter).  The box's sides lie on the staggered grid's faces: each side carries its own normal velocity
and the fluxes are central, second order; the time derivative is taken over the step.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import torch

from .grid import G, Grid
from .motion import Load


@dataclass(frozen=True)
class Box:
    """Cells ``[i0, i1) x [j0, j1)`` (padded indices): the control volume whose sides are the x-faces
    i0 and i1 and the y-faces j0 and j1."""

    i0: int
    i1: int
    j0: int
    j1: int

    def overlaps(self, other: Box) -> bool:
        return self.i0 < other.i1 and other.i0 < self.i1 and self.j0 < other.j1 and other.j0 < self.j1


def box_around(grid: Grid, centre, radius: float, margin_cells: float) -> Box:
    """The box of whole cells that holds the circle of ``radius`` [m] about ``centre`` plus ``margin_cells``,
    kept one cell inside the domain (so that its fluxes never reach a boundary's ghost values)."""
    dx, (ox, oy) = grid.dx, grid.origin
    half = radius + margin_cells * dx
    return Box(max(G + 1, int(math.floor((centre[0] - half - ox) / dx)) + G),
               min(grid.nx + G - 1, int(math.ceil((centre[0] + half - ox) / dx)) + G),
               max(G + 1, int(math.floor((centre[1] - half - oy) / dx)) + G),
               min(grid.ny + G - 1, int(math.ceil((centre[1] + half - oy) / dx)) + G))


def _surface_flux(u, v, p, i0: int, i1: int, j0: int, j1: int, geo: torch.Tensor) -> torch.Tensor:
    """(F_x, F_y, M_z) of the box's sides as a float64 tensor; ``geo`` = (dx, grid origin x, y, moment
    origin x, y, ρν, ρ)."""
    dx, ox, oy, x0, y0, mu, rho = geo.unbind()
    J = slice(j0, j1)
    I = slice(i0, i1)
    yc = oy + (torch.arange(j0, j1, dtype=torch.float64, device=u.device) - 1.5) * dx
    xc = ox + (torch.arange(i0, i1, dtype=torch.float64, device=u.device) - 1.5) * dx
    mu_, rho_, dx_ = mu.to(u.dtype), rho.to(u.dtype), dx.to(u.dtype)
    total = torch.zeros(3, dtype=torch.float64, device=u.device)
    for i, s in ((i1, 1.0), (i0, -1.0)):  # the x-faces: n = (s, 0)
        uf = u[i, J]
        vf = 0.25 * (v[i - 1, J] + v[i, J] + v[i - 1, j0 + 1:j1 + 1] + v[i, j0 + 1:j1 + 1])
        pf = 0.5 * (p[i - 1, J] + p[i, J])
        dudx = (u[i + 1, J] - u[i - 1, J]) / (2 * dx_)
        dudy = (u[i, j0 + 1:j1 + 1] - u[i, j0 - 1:j1 - 1]) / (2 * dx_)
        dvdx = (v[i, J] + v[i, j0 + 1:j1 + 1] - v[i - 1, J] - v[i - 1, j0 + 1:j1 + 1]) / (2 * dx_)
        tx = s * (-pf + 2 * mu_ * dudx - rho_ * uf * uf) * dx_
        ty = s * (mu_ * (dudy + dvdx) - rho_ * vf * uf) * dx_
        xs = ox + (i - G) * dx
        total = total + torch.stack((tx.sum().double(), ty.sum().double(),
                                     ((xs - x0) * ty.double() - (yc - y0) * tx.double()).sum()))
    for j, s in ((j1, 1.0), (j0, -1.0)):  # the y-faces: n = (0, s)
        vf = v[I, j]
        uf = 0.25 * (u[I, j - 1] + u[i0 + 1:i1 + 1, j - 1] + u[I, j] + u[i0 + 1:i1 + 1, j])
        pf = 0.5 * (p[I, j - 1] + p[I, j])
        dvdy = (v[I, j + 1] - v[I, j - 1]) / (2 * dx_)
        dvdx = (v[i0 + 1:i1 + 1, j] - v[i0 - 1:i1 - 1, j]) / (2 * dx_)
        dudy = (u[I, j] + u[i0 + 1:i1 + 1, j] - u[I, j - 1] - u[i0 + 1:i1 + 1, j - 1]) / (2 * dx_)
        tx = s * (mu_ * (dudy + dvdx) - rho_ * uf * vf) * dx_
        ty = s * (-pf + 2 * mu_ * dvdy - rho_ * vf * vf) * dx_
        ys = oy + (j - G) * dx
        total = total + torch.stack((tx.sum().double(), ty.sum().double(),
                                     ((xc - x0) * ty.double() - (ys - y0) * tx.double()).sum()))
    return total


def _fluid_momentum(u, v, m0u, m0v, i0: int, i1: int, j0: int, j1: int, geo: torch.Tensor) -> torch.Tensor:
    """(P_x, P_y, L_z) of the box as a float64 tensor (``geo`` as in _surface_flux)."""
    dx, ox, oy, x0, y0, _, rho = geo.unbind()
    dev = u.device
    wi = torch.ones(i1 - i0 + 1, dtype=torch.float64, device=dev)
    wi[0] = wi[-1] = 0.5
    wj = torch.ones(j1 - j0 + 1, dtype=torch.float64, device=dev)
    wj[0] = wj[-1] = 0.5
    qu = (m0u[i0:i1 + 1, j0:j1] * u[i0:i1 + 1, j0:j1]).double() * wi[:, None]
    qv = (m0v[i0:i1, j0:j1 + 1] * v[i0:i1, j0:j1 + 1]).double() * wj[None, :]
    yu = oy + (torch.arange(j0, j1, dtype=torch.float64, device=dev) - 1.5) * dx - y0
    xv = ox + (torch.arange(i0, i1, dtype=torch.float64, device=dev) - 1.5) * dx - x0
    a = rho * dx * dx
    return torch.stack((qu.sum(), qv.sum(), (qv * xv[:, None]).sum() - (qu * yu[None, :]).sum())) * a


@functools.cache
def _kernels(compiled: bool):
    # each side's fluxes are some forty small slices: fused, a load costs a tenth of the eager ops' overhead
    if not compiled:
        return _surface_flux, _fluid_momentum
    return torch.compile(_surface_flux, dynamic=None), torch.compile(_fluid_momentum, dynamic=None)


def _geometry(grid: Grid, origin, nu: float, density: float, device) -> torch.Tensor:
    return torch.tensor((grid.dx, *grid.origin, *origin, density * nu, density), dtype=torch.float64, device=device)


def surface_flux(box: Box, grid: Grid, u: torch.Tensor, v: torch.Tensor, p: torch.Tensor, nu: float,
                 density: float, origin, compiled: bool = False) -> tuple[float, float, float]:
    """∮ (-p n + τ·n - ρ u (u·n)) ds over the box's sides [N/m] and its moment about ``origin`` [N m/m]
    (``compiled``: through torch.compile, the eager function being the reference)."""
    geo = _geometry(grid, origin, nu, density, u.device)
    return tuple(_kernels(compiled)[0](u, v, p, box.i0, box.i1, box.j0, box.j1, geo).tolist())


def fluid_momentum(box: Box, grid: Grid, u: torch.Tensor, v: torch.Tensor, m0u: torch.Tensor, m0v: torch.Tensor,
                   density: float, origin, compiled: bool = False) -> tuple[float, float, float]:
    """∫ ρ μ0 u dA over the box [kg/s per m] and its angular momentum ∫ ρ μ0 r×u dA about ``origin``
    (the faces on the box's sides count half)."""
    geo = _geometry(grid, origin, 0.0, density, u.device)
    return tuple(_kernels(compiled)[1](u, v, m0u, m0v, box.i0, box.i1, box.j0, box.j1, geo).tolist())


@dataclass(frozen=True)
class Snapshot:
    """The fluid's momentum in each body's box at the start of a step (the time derivative's first end)."""

    u: torch.Tensor
    v: torch.Tensor
    m0u: torch.Tensor
    m0v: torch.Tensor


def load(box: Box, grid: Grid, u, v, p, m0u, m0v, start: Snapshot | None, dt: float, nu: float, density: float,
         origin, compiled: bool = False) -> Load:
    """The fluid's load on the body inside ``box`` at the end of a step of ``dt`` [s] from ``start``
    (None: steady, no time derivative), moment about ``origin``."""
    sx, sy, sz = surface_flux(box, grid, u, v, p, nu, density, origin, compiled)
    if start is not None and dt > 0:
        px1, py1, l1 = fluid_momentum(box, grid, u, v, m0u, m0v, density, origin, compiled)
        px0, py0, l0 = fluid_momentum(box, grid, start.u, start.v, start.m0u, start.m0v, density, origin, compiled)
        sx -= (px1 - px0) / dt
        sy -= (py1 - py0) / dt
        sz -= (l1 - l0) / dt
    return Load(sx, sy, sz, tuple(origin))
