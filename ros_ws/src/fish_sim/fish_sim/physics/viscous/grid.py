"""The uniform staggered (MAC) grid of the viscous solver, with two ghost layers on every side.

Every field is a tensor of the padded shape ``(nx + 4, ny + 4)``; index ``(i, j)`` names

- the cell whose centre is at ``x0 + (i - 1.5) dx, y0 + (j - 1.5) dx`` (pressure, the BDIM moments of
  the cell centre),
- its lower x-face at ``x0 + (i - 2) dx`` (the x-velocity ``u[i, j]``) and its lower y-face at
  ``y0 + (j - 2) dx`` (the y-velocity ``v[i, j]``).

So the interior cells are ``i in [2, nx + 2)``, ``j in [2, ny + 2)``; the domain's left boundary is the
face ``u[2, :]`` and its right boundary ``u[nx + 2, :]``; the bottom and top are ``v[:, 2]`` and
``v[:, ny + 2]``.  Two ghost layers let the QUICK stencil reach two cells upstream everywhere.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

G = 2  # ghost layers of every field


@dataclass(frozen=True)
class Grid:
    """``nx`` by ``ny`` square cells of side ``dx`` [m], lower-left corner at ``origin`` [m].

    ``dtype`` is ``torch.float32`` or ``torch.float64``; ``device`` ``"cpu"`` or ``"cuda"``.
    """

    nx: int
    ny: int
    dx: float
    origin: tuple[float, float] = (0.0, 0.0)
    dtype: torch.dtype = torch.float32
    device: str = "cpu"

    def __post_init__(self):
        for name in ("nx", "ny"):
            n = getattr(self, name)
            if not isinstance(n, int) or isinstance(n, bool) or n < 8:
                raise ValueError(f"grid.{name} must be an integer >= 8, got {n!r}")
        if not (isinstance(self.dx, (int, float)) and math.isfinite(self.dx) and self.dx > 0):
            raise ValueError(f"grid.dx must be a finite length > 0 [m], got {self.dx!r}")
        if len(self.origin) != 2 or not all(math.isfinite(float(c)) for c in self.origin):
            raise ValueError(f"grid.origin must be two finite coordinates [m], got {self.origin!r}")
        if self.dtype not in (torch.float32, torch.float64):
            raise ValueError(f"grid.dtype must be torch.float32 or torch.float64, got {self.dtype!r}")
        if str(self.device) not in ("cpu", "cuda") and not str(self.device).startswith("cuda:"):
            raise ValueError(f"grid.device must be 'cpu' or 'cuda', got {self.device!r}")

    @classmethod
    def box(cls, width: float, height: float, dx: float, origin=(0.0, 0.0), **kw) -> Grid:
        """The grid of a ``width`` x ``height`` [m] box with cells of side ``dx`` (sizes rounded)."""
        return cls(int(round(width / dx)), int(round(height / dx)), float(dx), tuple(map(float, origin)), **kw)

    @property
    def shape(self) -> tuple[int, int]:
        """Padded shape of every field."""
        return (self.nx + 2 * G, self.ny + 2 * G)

    @property
    def cells(self) -> int:
        return self.nx * self.ny

    @property
    def width(self) -> float:
        return self.nx * self.dx

    @property
    def height(self) -> float:
        return self.ny * self.dx

    def zeros(self) -> torch.Tensor:
        return torch.zeros(self.shape, dtype=self.dtype, device=self.device)

    def tensor(self, value) -> torch.Tensor:
        return torch.as_tensor(value, dtype=self.dtype, device=self.device)

    def axes(self, where: str) -> tuple[torch.Tensor, torch.Tensor]:
        """1D coordinates [m] along x and y of the padded index range for ``where`` in ``cell``, ``u``, ``v``.

        ``cell``: centres; ``u``: x-faces (x at the face, y at the centre); ``v``: y-faces.
        """
        i = torch.arange(self.nx + 2 * G, dtype=torch.float64)
        j = torch.arange(self.ny + 2 * G, dtype=torch.float64)
        sx = 2.0 if where == "u" else 1.5
        sy = 2.0 if where == "v" else 1.5
        if where not in ("cell", "u", "v"):
            raise ValueError(f"where must be 'cell', 'u' or 'v', got {where!r}")
        x = self.origin[0] + (i - sx) * self.dx
        y = self.origin[1] + (j - sy) * self.dx
        return x.to(self.dtype).to(self.device), y.to(self.dtype).to(self.device)

    def interior(self, a: torch.Tensor) -> torch.Tensor:
        """The view of ``a`` on the interior cells (no ghosts)."""
        return a[G:-G, G:-G]

    def contains(self, x: float, y: float) -> bool:
        x0, y0 = self.origin
        return x0 <= x <= x0 + self.width and y0 <= y <= y0 + self.height
