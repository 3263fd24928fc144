"""Matrix-free geometric multigrid for the projection's variable-coefficient Poisson equation.

Solves  Σ_faces L (x_nb - x) = b  on the cells of a grid: L is the zeroth BDIM moment μ0 of each face
(1 in the fluid, 0 inside a body, smooth between), so the equation is ∇·(μ0 ∇x) = ∇·u* in grid units.
The sides of the domain are homogeneous Neumann (L = 0 on boundary faces) or periodic, so the problem is
singular: the residual's mean over the fluid cells is removed, and cells cut off by a body (no open
face) keep their value.

Levels are built by aggregation as in WaterLily's MultiLevelPoisson: a coarse cell is 2 x 2 fine cells,
the residual restricts by summing, corrections prolong by injection, and a coarse face coefficient is
half the sum of its two fine faces.  V-cycles with red-black Gauss-Seidel (or damped Jacobi) smoothing
run until the max-norm residual is below the tolerance; the coarsest level is solved by
Jacobi-preconditioned conjugate gradients.  Every level stores x with one ghost layer.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

MIN_LEVELS = 3
MAX_COARSE_CELLS = 4096


@dataclass
class PoissonStats:
    """What the last solve did: V-cycles, the max-norm residual before and after, converged or not."""

    cycles: int = 0
    residual0: float = 0.0
    residual: float = 0.0
    converged: bool = True


def levels_for(nx: int, ny: int) -> int:
    """Number of levels the grid coarsens to (halving while both sizes are even and > 4)."""
    n = 1
    while nx % 2 == 0 and ny % 2 == 0 and nx > 4 and ny > 4:
        nx, ny, n = nx // 2, ny // 2, n + 1
    return n


def check_coarsenable(nx: int, ny: int) -> int:
    """Levels of an nx x ny grid, or ValueError if the multigrid cannot coarsen it enough."""
    n = levels_for(nx, ny)
    cx, cy = nx >> (n - 1), ny >> (n - 1)
    if n < MIN_LEVELS or cx * cy > MAX_COARSE_CELLS:
        raise ValueError(
            f"grid {nx} x {ny}: the multigrid coarsens it to {n} levels with a {cx} x {cy} coarsest grid; "
            f"it needs >= {MIN_LEVELS} levels and <= {MAX_COARSE_CELLS} coarsest cells "
            f"(choose nx and ny divisible by a larger power of two)")
    return n


class Level:
    """One grid level: the four face coefficients of every cell, its diagonal and work arrays."""

    def __init__(self, lx: torch.Tensor, ly: torch.Tensor, periodic: tuple[bool, bool]):
        # lx, ly: face coefficients with one ghost layer, lx[i, j] on the lower x-face of cell (i, j)
        self.n, self.m = lx.shape[0] - 2, lx.shape[1] - 2
        self.periodic = periodic
        self.lx, self.ly = lx, ly
        n, m = self.n, self.m
        self.le = lx[2:n + 2, 1:m + 1].contiguous()
        self.lw = lx[1:n + 1, 1:m + 1].contiguous()
        self.ln = ly[1:n + 1, 2:m + 2].contiguous()
        self.ls = ly[1:n + 1, 1:m + 1].contiguous()
        d = -(self.le + self.lw + self.ln + self.ls)
        open_ = d.abs() > 1e-6
        self.fluid = open_.to(d.dtype)
        self.inv_d = torch.where(open_, 1.0 / torch.where(open_, d, torch.ones_like(d)), torch.zeros_like(d))
        self.d = d
        self.n_fluid = float(self.fluid.sum().item())
        ii = torch.arange(n, device=d.device).view(-1, 1)
        jj = torch.arange(m, device=d.device).view(1, -1)
        red = ((ii + jj) % 2 == 0).to(d.dtype)
        self.w_red = self.inv_d * red
        self.w_black = self.inv_d * (1.0 - red)
        self.x = torch.zeros(n + 2, m + 2, dtype=d.dtype, device=d.device)
        self.b = torch.zeros(n, m, dtype=d.dtype, device=d.device)

    def fill_ghosts(self, x: torch.Tensor) -> None:
        if self.periodic[0]:
            x[0] = x[self.n]
            x[self.n + 1] = x[1]
        if self.periodic[1]:
            x[:, 0] = x[:, self.m]
            x[:, self.m + 1] = x[:, 1]

    def apply(self, x: torch.Tensor) -> torch.Tensor:
        """A x on the interior (x with ghosts)."""
        self.fill_ghosts(x)
        c = x[1:-1, 1:-1]
        return (self.le * x[2:, 1:-1] + self.lw * x[:-2, 1:-1] + self.ln * x[1:-1, 2:] + self.ls * x[1:-1, :-2]
                + self.d * c)

    def residual(self, x: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
        return (b - self.apply(x)) * self.fluid

    def smooth(self, x: torch.Tensor, b: torch.Tensor, sweeps: int, method: str) -> None:
        xi = x[1:-1, 1:-1]
        for _ in range(sweeps):
            if method == "gauss_seidel":
                xi += self.w_red * (b - self.apply(x))
                xi += self.w_black * (b - self.apply(x))
            else:  # damped Jacobi, ω = 4/5 (the 5-point stencil's best smoothing weight)
                xi += 0.8 * self.inv_d * (b - self.apply(x))

    def conjugate_gradient(self, x: torch.Tensor, b: torch.Tensor, iterations: int) -> None:
        """Jacobi-preconditioned CG on this level (the coarsest), from x, at most ``iterations`` steps."""
        xi = x[1:-1, 1:-1]
        r = self.residual(x, b)
        z = r * self.inv_d
        p = torch.zeros_like(x)
        p[1:-1, 1:-1] = z
        rho = float((r * z).sum())
        scale = float(b.abs().sum()) + 1e-30
        for _ in range(iterations):
            if abs(rho) < 1e-24 * scale * scale:
                break
            q = self.apply(p) * self.fluid
            pq = float((p[1:-1, 1:-1] * q).sum())
            if pq == 0.0:
                break
            alpha = rho / pq
            xi += alpha * p[1:-1, 1:-1]
            r -= alpha * q
            z = r * self.inv_d
            rho_new = float((r * z).sum())
            p[1:-1, 1:-1] = z + (rho_new / rho) * p[1:-1, 1:-1]
            rho = rho_new


def restrict_coefficients(lx: torch.Tensor, ly: torch.Tensor):
    """Coarse face coefficients (one ghost layer): half the sum of the two fine faces of each coarse face."""
    n, m = lx.shape[0] - 2, lx.shape[1] - 2
    cn, cm = n // 2, m // 2
    clx = torch.zeros(cn + 2, cm + 2, dtype=lx.dtype, device=lx.device)
    cly = torch.zeros_like(clx)
    clx[1:cn + 2, 1:cm + 1] = 0.5 * (lx[1:n + 2:2, 1:m + 1:2] + lx[1:n + 2:2, 2:m + 2:2])
    cly[1:cn + 1, 1:cm + 2] = 0.5 * (ly[1:n + 1:2, 1:m + 2:2] + ly[2:n + 2:2, 1:m + 2:2])
    return clx, cly


def restrict(r: torch.Tensor) -> torch.Tensor:
    """Sum of each 2 x 2 block of an interior array."""
    return r[0::2, 0::2] + r[1::2, 0::2] + r[0::2, 1::2] + r[1::2, 1::2]


def prolong(xc: torch.Tensor) -> torch.Tensor:
    """Injection of a coarse interior array onto the fine cells."""
    n, m = xc.shape
    return xc[:, None, :, None].expand(n, 2, m, 2).reshape(2 * n, 2 * m)


class MultigridPoisson:
    """The multigrid solver of one grid; ``update(lx, ly)`` when the bodies move, ``solve(x, b)`` each step.

    ``tol`` is absolute, in the units of b (the max-norm of the residual, i.e. of Δx ∇·u after the
    projection [m/s]); ``max_cycles`` V-cycles at most.
    """

    def __init__(self, lx: torch.Tensor, ly: torch.Tensor, periodic=(False, False), tol: float = 1e-5,
                 max_cycles: int = 40, smoother: str = "gauss_seidel", pre_sweeps: int = 1, post_sweeps: int = 1,
                 coarse_iterations: int = 200):
        if smoother not in ("gauss_seidel", "jacobi"):
            raise ValueError(f"smoother must be 'gauss_seidel' or 'jacobi', got {smoother!r}")
        if not tol > 0:
            raise ValueError(f"poisson tol must be > 0, got {tol!r}")
        if max_cycles < 1:
            raise ValueError(f"max_cycles must be >= 1, got {max_cycles!r}")
        self.n_levels = check_coarsenable(lx.shape[0] - 2, lx.shape[1] - 2)
        self.periodic = tuple(periodic)
        self.tol, self.max_cycles, self.smoother = tol, max_cycles, smoother
        self.pre, self.post, self.coarse_iterations = pre_sweeps, post_sweeps, coarse_iterations
        self.stats = PoissonStats()
        self.update(lx, ly)

    def update(self, lx: torch.Tensor, ly: torch.Tensor) -> None:
        """Rebuild every level from new fine face coefficients (one ghost layer, zero on Neumann sides)."""
        self.levels = [Level(lx, ly, self.periodic)]
        for _ in range(self.n_levels - 1):
            lx, ly = restrict_coefficients(lx, ly)
            self.levels.append(Level(lx, ly, self.periodic))

    def _remove_mean(self, r: torch.Tensor, level: Level) -> torch.Tensor:
        return r - level.fluid * (r.sum() / max(level.n_fluid, 1.0))

    def vcycle(self, k: int = 0) -> None:
        lev = self.levels[k]
        if k == self.n_levels - 1:
            lev.conjugate_gradient(lev.x, lev.b, self.coarse_iterations)
            return
        lev.smooth(lev.x, lev.b, self.pre, self.smoother)
        coarse = self.levels[k + 1]
        coarse.b = self._remove_mean(restrict(lev.residual(lev.x, lev.b)), coarse)
        coarse.x.zero_()
        self.vcycle(k + 1)
        lev.x[1:-1, 1:-1] += prolong(coarse.x[1:-1, 1:-1])
        lev.smooth(lev.x, lev.b, self.post, self.smoother)

    def solve(self, x: torch.Tensor, b: torch.Tensor) -> PoissonStats:
        """Solve A x = b in place on ``x`` (interior shape, the initial guess on entry); b interior shape."""
        top = self.levels[0]
        top.b = self._remove_mean(b * top.fluid, top)
        top.x[1:-1, 1:-1] = x
        r = top.residual(top.x, top.b)
        res0 = res = float(r.abs().max())
        cycles = 0
        while res > self.tol and cycles < self.max_cycles:
            self.vcycle(0)
            cycles += 1
            res = float(top.residual(top.x, top.b).abs().max())
            if res != res:
                break
        x.copy_(top.x[1:-1, 1:-1])
        self.stats = PoissonStats(cycles, res0, res, res <= self.tol)
        return self.stats
