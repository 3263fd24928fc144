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
import torch.nn.functional as F

from .kernels import kernels, level_tensors, wrap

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
    """One grid level: face coefficients (one ghost layer), the diagonal's inverse and colour masks."""

    def __init__(self, lx: torch.Tensor, ly: torch.Tensor, derived: tuple[torch.Tensor, ...] | None = None):
        # lx[i, j] on the lower x-face of cell (i, j); ly likewise in y
        self.n, self.m = lx.shape[0] - 2, lx.shape[1] - 2
        self.lx, self.ly = lx, ly
        fluid, inv_d, w_red, w_black, w_jacobi, count = derived or level_tensors(lx, ly)
        self.fluid, self.inv_d = fluid, inv_d
        self.w_red, self.w_black, self.w_jacobi = w_red, w_black, w_jacobi
        self._count = count
        self.n_fluid = float(count)
        self.x: torch.Tensor | None = None  # the finest level's solution and right-hand side, set by solve()
        self.b: torch.Tensor | None = None

    @property
    def tensors(self) -> tuple:
        # the count as a tensor: a compiled V-cycle would otherwise specialise (and recompile) on its value,
        # which changes whenever a moving body opens or closes a cell
        return (self.lx, self.ly, self.fluid, self.w_red, self.w_black, self.w_jacobi, self.inv_d,
                self._count.clamp(min=1.0))


class MultigridPoisson:
    """The multigrid solver of one grid; ``update(lx, ly)`` when the bodies move, ``solve(x, b)`` each step.

    ``tol`` is absolute, in the units of b (the max-norm of the residual, i.e. of Δx ∇·u after the
    projection [m/s]); ``max_cycles`` V-cycles at most.  ``compiled`` runs the kernels through
    ``torch.compile`` (kernels.py).
    """

    def __init__(self, lx: torch.Tensor, ly: torch.Tensor, periodic=(False, False), tol: float = 1e-5,
                 max_cycles: int = 40, smoother: str = "gauss_seidel", pre_sweeps: int = 1, post_sweeps: int = 1,
                 coarse_iterations: int = 200, compiled: bool = False):
        if smoother not in ("gauss_seidel", "jacobi"):
            raise ValueError(f"smoother must be 'gauss_seidel' or 'jacobi', got {smoother!r}")
        if not tol > 0:
            raise ValueError(f"poisson tol must be > 0, got {tol!r}")
        if max_cycles < 1:
            raise ValueError(f"max_cycles must be >= 1, got {max_cycles!r}")
        self.n_levels = check_coarsenable(lx.shape[0] - 2, lx.shape[1] - 2)
        self.periodic = tuple(bool(p) for p in periodic)
        self.tol, self.max_cycles, self.smoother = tol, max_cycles, smoother
        self.pre, self.post, self.coarse_iterations = pre_sweeps, post_sweeps, coarse_iterations
        self.k = kernels(compiled)
        self.stats = PoissonStats()
        self.update(lx, ly)

    def update(self, lx: torch.Tensor, ly: torch.Tensor) -> None:
        """Rebuild every level from new fine face coefficients (one ghost layer, zero on Neumann sides)."""
        self.levels = [Level(t[0], t[1], t[2:]) for t in self.k.hierarchy(lx, ly, self.n_levels)]
        self._tensors = tuple(lev.tensors for lev in self.levels)
        coarse = self.levels[-1]
        # CG on an n x m Laplacian converges in O(max(n, m)) steps; each step is unrolled in the compiled V-cycle
        self._coarse_its = min(self.coarse_iterations, 2 * max(coarse.n, coarse.m) + 8)

    def residual(self, lev: Level, x: torch.Tensor) -> torch.Tensor:
        return self.k.residual(x, lev.b, lev.lx, lev.ly, lev.fluid, *self.periodic)

    @staticmethod
    def _remove_mean(r: torch.Tensor, level: Level) -> torch.Tensor:
        return r - level.fluid * (r.sum() / max(level.n_fluid, 1.0))

    def solve(self, x: torch.Tensor, b: torch.Tensor) -> PoissonStats:
        """Solve A x = b (interior shapes), ``x`` the initial guess.  The solution, with its ghost layer
        filled, is left in ``levels[0].x``."""
        top = self.levels[0]
        top.b = self._remove_mean(b * top.fluid, top)
        top.x = F.pad(x, (1, 1, 1, 1))
        res0 = res = float(self.residual(top, top.x).abs().max())
        cycles = 0
        x = top.x
        while res > self.tol and cycles < self.max_cycles:
            x, r = self.k.vcycle(x, top.b, self._tensors, self.smoother, self.pre, self.post, self._coarse_its,
                                 *self.periodic)
            cycles += 1
            res = float(r)
            if res != res:
                break
        top.x = wrap(x, *self.periodic)
        self.stats = PoissonStats(cycles, res0, res, res <= self.tol)
        return self.stats
