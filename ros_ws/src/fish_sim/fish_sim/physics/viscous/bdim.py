"""The Boundary Data Immersion Method's kernel moments (Weymouth & Yue 2011; Maertens & Weymouth 2015).

With d the signed distance to a body (grid units, negative inside) and ε the kernel's half width, the
smoothed step μ0 and the first moment μ1 of the cosine kernel K(d) = (1 + cos πd) / 2 are

    μ0(d) = 1/2 + d/2 + sin(πd) / (2π),
    μ1(d) = ε [ (1 - d²)/4 - (d sin(πd) + (1 + cos πd)/π) / (2π) ],   d = clamp(d/ε, -1, 1),

and the BDIM velocity update of a face is

    u = V + μ0 (u_f - V) + μ1 n·∇(u_f - V)

(u_f the fluid's update, V the body's velocity): the fluid's equation far from the body, the body's
motion inside it, and a first-order-accurate blend across the wall (the μ1 term makes it second order).
The projection then uses μ0 as the coefficient of its Poisson equation.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F


def kernel(d: torch.Tensor) -> torch.Tensor:
    """K(d) = (1 + cos πd) / 2 on d in [-1, 1] (d in kernel widths), zero outside."""
    return torch.where(d.abs() < 1.0, 0.5 + 0.5 * torch.cos(math.pi * d), torch.zeros_like(d))


def mu0(d: torch.Tensor, eps: float = 1.0) -> torch.Tensor:
    """Zeroth moment: 0 inside, 1 in the fluid, smooth across |d| < ε (d and ε in cells)."""
    s = (d / eps).clamp(-1.0, 1.0)
    return 0.5 + 0.5 * s + 0.5 * torch.sin(math.pi * s) / math.pi


def mu1(d: torch.Tensor, eps: float = 1.0) -> torch.Tensor:
    """First moment [cells]: nonzero only across |d| < ε."""
    s = (d / eps).clamp(-1.0, 1.0)
    return eps * (0.25 * (1.0 - s * s) - 0.5 * (s * torch.sin(math.pi * s) + (1.0 + torch.cos(math.pi * s)) / math.pi)
                  / math.pi)


def blend(f: torch.Tensor, m0: torch.Tensor, m1x: torch.Tensor, m1y: torch.Tensor, vb: torch.Tensor) -> torch.Tensor:
    """V + μ0 (f - V) + μ1 n·∇(f - V) of a padded face field (central differences; the outermost ghost
    ring keeps V + μ0 (f - V)).  ``m1x``, ``m1y`` are μ1 n_x and μ1 n_y of each face; ``vb`` the body's
    velocity of each face."""
    g = f - vb
    grad = F.pad(m1x[1:-1, 1:-1] * (g[2:, 1:-1] - g[:-2, 1:-1]) + m1y[1:-1, 1:-1] * (g[1:-1, 2:] - g[1:-1, :-2]),
                 (1, 1, 1, 1))
    return vb + m0 * g + 0.5 * grad
