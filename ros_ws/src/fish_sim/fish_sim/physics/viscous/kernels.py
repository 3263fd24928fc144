"""The solver's whole-array kernels, eager (the reference) or fused by ``torch.compile`` (the fast path).

Each kernel is a pure function of tensors and Python numbers that returns new tensors, written once and
run either way: :func:`kernels` returns them as they are or compiled (inductor: C++ on the CPU, Triton
on CUDA), and the tests check that both give the same step.  Fields have the padded layouts of grid.py
(velocity: two ghost layers) and multigrid.py (Poisson levels: one).
"""

from __future__ import annotations

import functools
from types import SimpleNamespace

import torch
import torch.nn.functional as F

from .bdim import blend
from .convection import momentum_rhs

G = 2


def rhs(u, v, nu: float, dx: float):
    """-∇·(u u) + ν ∇²u of both components [m/s²] (convection.py)."""
    return momentum_rhs(u, v, nu, dx, u.shape[0] - 2 * G, u.shape[1] - 2 * G)


def stage(u0, v0, ru, rv, dt: float, bu, bv):
    """B(u⁰ + Δt r): the fluid's update blended with the bodies' (bdim.py); ``bu``/``bv`` the moments
    (μ0, μ1 n_x, μ1 n_y, V) of the x- and y-faces, or None without bodies."""
    fu, fv = u0 + dt * ru, v0 + dt * rv
    if bu is None:
        return fu, fv
    return blend(fu, *bu), blend(fv, *bv)


def heun(us, vs, u0, v0, ru, rv, dt: float, bu, bv):
    """The corrector's (u' + B(u⁰ + Δt r(u'))) / 2."""
    fu, fv = stage(u0, v0, ru, rv, dt, bu, bv)
    return 0.5 * (us + fu), 0.5 * (vs + fv)


def divergence(u, v):
    """Σ_faces of the interior cells' outflow [m/s] (Δx ∇·u)."""
    nx, ny = u.shape[0] - 2 * G, u.shape[1] - 2 * G
    return (u[G + 1:nx + G + 1, G:ny + G] - u[G:nx + G, G:ny + G]) + (v[G:nx + G, G + 1:ny + G + 1] - v[G:nx + G, G:ny + G])


def subtract_gradient(u, v, lu, lv, x):
    """u - μ0 ∂x on every face between two cells (x with one ghost layer, grid units)."""
    nx, ny = u.shape[0] - 2 * G, u.shape[1] - 2 * G
    gu = F.pad(lu[G:nx + G + 1, G:ny + G] * (x[1:nx + 2, 1:ny + 1] - x[0:nx + 1, 1:ny + 1]), (G, G, G, G - 1))
    gv = F.pad(lv[G:nx + G, G:ny + G + 1] * (x[1:nx + 1, 1:ny + 2] - x[1:nx + 1, 0:ny + 1]), (G, G - 1, G, G))
    return u - gu, v - gv


def cfl_rate(u, v):
    """max over cells of the outflowing face speeds [m/s]."""
    nx, ny = u.shape[0] - 2 * G, u.shape[1] - 2 * G
    out = (u[G + 1:nx + G + 1, G:ny + G].clamp(min=0) - u[G:nx + G, G:ny + G].clamp(max=0)
           + v[G:nx + G, G + 1:ny + G + 1].clamp(min=0) - v[G:nx + G, G:ny + G].clamp(max=0))
    return out.max()


# ---- multigrid (one ghost layer) ---------------------------------------------------------------------
def wrap(x, px: bool, py: bool):
    """x with its ghost layer filled periodically along the periodic directions."""
    if px:
        x = torch.cat((x[-2:-1], x[1:-1], x[1:2]), 0)
    if py:
        x = torch.cat((x[:, -2:-1], x[:, 1:-1], x[:, 1:2]), 1)
    return x


def operator(x, lx, ly):
    """A x = Σ_faces L (x_nb - x) on the interior."""
    c = x[1:-1, 1:-1]
    return (lx[2:, 1:-1] * (x[2:, 1:-1] - c) + lx[1:-1, 1:-1] * (x[:-2, 1:-1] - c)
            + ly[1:-1, 2:] * (x[1:-1, 2:] - c) + ly[1:-1, 1:-1] * (x[1:-1, :-2] - c))


def residual(x, b, lx, ly, fluid, px: bool, py: bool):
    return (b - operator(wrap(x, px, py), lx, ly)) * fluid


def gauss_seidel(x, b, lx, ly, w_red, w_black, px: bool, py: bool):
    """One red-black Gauss-Seidel sweep (w = colour mask / diagonal)."""
    x = wrap(x, px, py)
    x = x + F.pad(w_red * (b - operator(x, lx, ly)), (1, 1, 1, 1))
    x = wrap(x, px, py)
    return x + F.pad(w_black * (b - operator(x, lx, ly)), (1, 1, 1, 1))


def jacobi(x, b, lx, ly, w, px: bool, py: bool):
    """One damped Jacobi sweep (w = ω / diagonal)."""
    x = wrap(x, px, py)
    return x + F.pad(w * (b - operator(x, lx, ly)), (1, 1, 1, 1))


def restrict(r):
    """Sum of each 2 x 2 block."""
    return r[0::2, 0::2] + r[1::2, 0::2] + r[0::2, 1::2] + r[1::2, 1::2]


def prolong_add(x, xc, fluid):
    """x (one ghost layer) plus the coarse interior correction injected onto the fine fluid cells
    (a cell closed by a body keeps its value)."""
    n, m = xc.shape
    e = xc[:, None, :, None].expand(n, 2, m, 2).reshape(2 * n, 2 * m)
    return x + F.pad(e * fluid, (1, 1, 1, 1))


def coarse_cg(x, b, lx, ly, fluid, inv_d, iterations: int, px: bool, py: bool):
    """``iterations`` steps of Jacobi-preconditioned conjugate gradients from x (one ghost layer), without
    data-dependent branches (so that it compiles into one graph): once the preconditioned residual has
    fallen to round-off (100 ε of its start) the remaining steps leave x as it is."""
    r = residual(x, b, lx, ly, fluid, px, py)
    z = r * inv_d
    p = z
    rho = (r * z).sum()
    # below this the residual is round-off and the directions no longer mean anything
    floor = rho.abs() * (100 * torch.finfo(x.dtype).eps) ** 2 + torch.finfo(x.dtype).tiny
    xi = x[1:-1, 1:-1]
    zero = torch.zeros_like(rho)
    for _ in range(iterations):
        q = -residual(F.pad(p, (1, 1, 1, 1)), torch.zeros_like(p), lx, ly, fluid, px, py)
        pq = (p * q).sum()
        live = (rho.abs() > floor) & (pq.abs() > torch.finfo(x.dtype).tiny)  # A is negative semi-definite: pq < 0
        alpha = torch.where(live, rho / torch.where(live, pq, torch.ones_like(pq)), zero)
        xi = xi + alpha * p
        r = r - alpha * q
        z = r * inv_d
        rho_new = (r * z).sum()
        beta = torch.where(live, rho_new / torch.where(live, rho, torch.ones_like(rho)), zero)
        p = z + beta * p
        rho = torch.where(live, rho_new, zero)
    return F.pad(xi, (1, 1, 1, 1))


def remove_mean(r, fluid, n_fluid):
    return r - fluid * (r.sum() / n_fluid)


def vcycle(x, b, levels, smoother: str, pre: int, post: int, coarse_iterations: int, px: bool, py: bool):
    """One V-cycle from the finest level down (recursive over ``levels``: tuples (lx, ly, fluid, w_red,
    w_black, w_jacobi, inv_d, n_fluid)); returns x and the max-norm residual after it."""

    def smooth(x, b, lev, sweeps):
        lx, ly, fluid, w_red, w_black, w_jacobi, inv_d, n_fluid = lev
        for _ in range(sweeps):
            if smoother == "gauss_seidel":
                x = gauss_seidel(x, b, lx, ly, w_red, w_black, px, py)
            else:
                x = jacobi(x, b, lx, ly, w_jacobi, px, py)
        return x

    def cycle(x, b, k):
        lev = levels[k]
        if k == len(levels) - 1:
            return coarse_cg(x, b, lev[0], lev[1], lev[2], lev[6], coarse_iterations, px, py)
        x = smooth(x, b, lev, pre)
        coarse = levels[k + 1]
        bc = remove_mean(restrict(residual(x, b, lev[0], lev[1], lev[2], px, py)), coarse[2], coarse[7])
        xc = cycle(torch.zeros((bc.shape[0] + 2, bc.shape[1] + 2), dtype=x.dtype, device=x.device), bc, k + 1)
        x = prolong_add(x, xc[1:-1, 1:-1], lev[2])
        return smooth(x, b, lev, post)

    x = cycle(x, b, 0)
    top = levels[0]
    return x, residual(x, b, top[0], top[1], top[2], px, py).abs().max()


def restrict_coefficients(lx: torch.Tensor, ly: torch.Tensor):
    """Coarse face coefficients (one ghost layer): half the sum of the two fine faces of each coarse face."""
    n, m = lx.shape[0] - 2, lx.shape[1] - 2
    cn, cm = n // 2, m // 2
    clx = torch.zeros(cn + 2, cm + 2, dtype=lx.dtype, device=lx.device)
    cly = torch.zeros_like(clx)
    clx[1:cn + 2, 1:cm + 1] = 0.5 * (lx[1:n + 2:2, 1:m + 1:2] + lx[1:n + 2:2, 2:m + 2:2])
    cly[1:cn + 1, 1:cm + 2] = 0.5 * (ly[1:n + 1:2, 1:m + 2:2] + ly[2:n + 2:2, 1:m + 2:2])
    return clx, cly


def level_tensors(lx: torch.Tensor, ly: torch.Tensor) -> tuple[torch.Tensor, ...]:
    """A level's derived arrays from its face coefficients: the fluid mask, the diagonal's inverse, the
    red and black Gauss-Seidel weights, the Jacobi weight, and the fluid cells' count (a 0-d tensor)."""
    n, m = lx.shape[0] - 2, lx.shape[1] - 2
    d = -(lx[2:n + 2, 1:m + 1] + lx[1:n + 1, 1:m + 1] + ly[1:n + 1, 2:m + 2] + ly[1:n + 1, 1:m + 1])
    open_ = d.abs() > 1e-6
    fluid = open_.to(d.dtype)
    inv_d = torch.where(open_, 1.0 / torch.where(open_, d, torch.ones_like(d)), torch.zeros_like(d))
    ii = torch.arange(n, device=d.device).view(-1, 1)
    jj = torch.arange(m, device=d.device).view(1, -1)
    red = ((ii + jj) % 2 == 0).to(d.dtype)
    # ω = 4/5, the 5-point stencil's best smoothing weight
    return fluid, inv_d, inv_d * red, inv_d * (1.0 - red), 0.8 * inv_d, fluid.sum()


def hierarchy(lx: torch.Tensor, ly: torch.Tensor, n_levels: int) -> list[tuple[torch.Tensor, ...]]:
    """Every level's (lx, ly, *level_tensors) from the finest face coefficients down."""
    out = []
    for k in range(n_levels):
        if k:
            lx, ly = restrict_coefficients(lx, ly)
        out.append((lx, ly, *level_tensors(lx, ly)))
    return out


# the kernels the solver and the multigrid call (the V-cycle calls the smoothers, the restriction, the
# prolongation and the coarse CG itself, inside its one compiled graph)
NAMES = ("rhs", "stage", "heun", "divergence", "subtract_gradient", "cfl_rate", "residual", "vcycle", "hierarchy")


@functools.cache
def kernels(compiled: bool) -> SimpleNamespace:
    """The kernels as plain functions, or each wrapped by ``torch.compile`` (specialised to each grid shape)."""
    fns = {name: globals()[name] for name in NAMES}
    if compiled:
        fns = {name: torch.compile(fn, dynamic=False) for name, fn in fns.items()}
    return SimpleNamespace(**fns)
