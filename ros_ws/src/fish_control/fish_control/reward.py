"""The tracking reward of eq. 2.13: r = -(u - u_t)^2 - 0.2 |u - u_t| - 0.5 theta_e^2 - 0.1 |theta_e|.

The L1 terms penalise the small biases that the L2 terms alone let through (§2.5.2).
"""

from __future__ import annotations

import numpy as np
import torch


def reward(u, theta_e, u_t):
    """Eq. 2.13 for arrays or tensors of forward speed u, heading error theta_e [rad] and target speed u_t."""
    if isinstance(u, torch.Tensor):
        du = u - u_t
        return -(du**2) - 0.2 * du.abs() - 0.5 * theta_e**2 - 0.1 * theta_e.abs()
    du = np.asarray(u, dtype=float) - np.asarray(u_t, dtype=float)
    te = np.asarray(theta_e, dtype=float)
    return -(du**2) - 0.2 * np.abs(du) - 0.5 * te**2 - 0.1 * np.abs(te)
