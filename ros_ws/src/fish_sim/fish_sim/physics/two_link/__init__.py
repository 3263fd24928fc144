"""Two-link Chaplygin sleigh with a torsional spring (chapter 3, Appendix A).

``model``: parameters, right-hand side of eq. 3.5 (generated from ``derivation``), integration,
energy, configuration of both links. ``analysis``: fixed points, energy-manifold reduction,
limit cycles and the T-periodic Poincaré map. ``derivation`` (sympy) is not imported at run time.
"""

from .model import (
    EPS_MAX_BUCKLED,
    Configuration,
    Trajectory,
    TwoLinkParams,
    configuration,
    energy,
    full_rhs,
    initial_state,
    integrate,
    integrate_full,
    rhs,
    step,
)

__all__ = [
    "EPS_MAX_BUCKLED",
    "Configuration",
    "Trajectory",
    "TwoLinkParams",
    "configuration",
    "energy",
    "full_rhs",
    "initial_state",
    "integrate",
    "integrate_full",
    "rhs",
    "step",
]
