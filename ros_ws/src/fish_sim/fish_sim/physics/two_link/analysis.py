"""Fixed points, energy-manifold reduction and limit cycles of the two-link sleigh (chapter 3).

Conservative system (c = 0, A = 0, eq. 3.11): straight fixed points u_x = ±√(2E); buckled fixed
points at δ = ±δ* (eq. 3.12), which exist for ε < 1 - 1/√2; dynamics on the energy manifold
(Appendix A, eq. A.13) and the eigenvalues of its Jacobian (Figs. 3.2-3.4).

Forced dissipative system (eq. 3.5): T-periodic Poincaré map (eq. 3.14), its fixed points (limit
cycles, Figs. 3.5-3.6) by Newton's method and its multipliers by finite differences (Fig. 3.7).
All quantities are rescaled (§3.2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from .model import EPS_MAX_BUCKLED, TwoLinkParams, _finite, _xi, energy, forces, integrate, rhs


# --------------------------------------------------------------------------------------------
# Conservative system: fixed points
# --------------------------------------------------------------------------------------------
def _energy_level(E) -> float:
    E = _finite("E", E)
    if E <= 0.0:
        raise ValueError(f"E must be positive, got {E}")
    return E


def straight_fixed_points(E: float) -> np.ndarray:
    """Straight fixed points ξ = (±√(2E), 0, 0, 0) at rescaled energy E; shape (2, 4), forward first."""
    u = math.sqrt(2.0 * _energy_level(E))
    return np.array([[u, 0.0, 0.0, 0.0], [-u, 0.0, 0.0, 0.0]])


def buckled_angle(eps: float) -> float:
    """δ* = arccos(ε(ε-2)/(ε-1)²) of eq. 3.12 (rad); ValueError unless 0 < ε < 1 - 1/√2."""
    eps = _finite("eps", eps)
    if not 0.0 < eps < EPS_MAX_BUCKLED:
        raise ValueError(f"eps must lie in (0, 1 - 1/sqrt(2) = {EPS_MAX_BUCKLED:.6f}) for buckled fixed points, got {eps}")
    return math.acos(eps * (eps - 2.0) / (eps - 1.0) ** 2)


def _buckled_quadratic(E: float, params: TwoLinkParams):
    """Coefficients of the buckled fixed-point conditions at δ = +δ*, ω2 = 0.

    There g1 = g2 = 0 for every (u_x, ω1) and g3 = a u_x ω1 + b ω1² + k (eq. 3.8 as derived);
    the energy (A.9) is ½ u_x² + n12 u_x ω1 + ½ n22 ω1² + V. Eliminating u_x = -(b s + k)/(a ω1)
    gives a quadratic q2 s² + q1 s + q0 = 0 in s = ω1² (the structure behind eq. A.14).
    """
    d = buckled_angle(params.eps)
    p = params.conservative()
    pts = np.array([[0.0, 0.0, 0.0, d], [0.0, 1.0, 0.0, d], [1.0, 1.0, 0.0, d], [0.0, 1.0, 0.0, d]])
    g3 = forces(pts, p)[:, 2]
    k = g3[0]
    b = g3[1] - k
    a = g3[2] - b - k
    e0 = energy(pts[0], p)  # potential ½α²δ*²
    n22 = 2.0 * (energy(pts[1], p) - e0)
    n12 = energy(pts[2], p) - e0 - 0.5 - 0.5 * n22
    q2 = b * b - 2.0 * n12 * a * b + n22 * a * a
    q1 = 2.0 * b * k - 2.0 * n12 * a * k - 2.0 * (E - e0) * a * a
    q0 = k * k
    return d, a, b, k, q2, q1, q0


def buckled_discriminant(E: float, params: TwoLinkParams) -> float:
    """Discriminant q1² - 4 q2 q0 of the buckled fixed-point quadratic; < 0 means no fixed point."""
    _, _, _, _, q2, q1, q0 = _buckled_quadratic(_energy_level(E), params)
    return q1 * q1 - 4.0 * q2 * q0


def buckled_fixed_points(E: float, params: TwoLinkParams) -> np.ndarray:
    """Buckled fixed points ξ* = (u_x*, ω1*, 0, +δ*) at energy E (eqs. 3.12, A.14-A.15).

    Returns shape (n, 4), n = 0, 2 or 4, sorted by decreasing u_x (the two forward ones first,
    the larger |ω1*| first); the mirror points at -δ* are (u_x, -ω1, 0, -δ*).
    """
    E = _energy_level(E)
    d, a, b, k, q2, q1, q0 = _buckled_quadratic(E, params)
    disc = q1 * q1 - 4.0 * q2 * q0
    if disc < 0.0:
        return np.zeros((0, 4))
    pts = []
    for s in ((-q1 + math.sqrt(disc)) / (2 * q2), (-q1 - math.sqrt(disc)) / (2 * q2)):
        if s <= 0.0:
            continue
        for w in (math.sqrt(s), -math.sqrt(s)):
            pts.append([-(b * s + k) / (a * w), w, 0.0, d])
    pts = np.array(pts).reshape(-1, 4)
    return pts[np.lexsort((-np.abs(pts[:, 1]), -np.sign(pts[:, 0])))]


def eps_lower_bound(E: float, params: TwoLinkParams, eps_min: float = 1e-4) -> float:
    """ε_l(E): the ε below which the buckled fixed points annihilate (saddle-node, Fig. 3.3).

    Found as the root of the discriminant in ε on (eps_min, 1 - 1/√2); NaN if none.
    """
    E = _energy_level(E)

    def f(e):
        return buckled_discriminant(E, params.replace(eps=e))

    grid = np.linspace(eps_min, EPS_MAX_BUCKLED * (1 - 1e-6), 400)
    vals = np.array([f(e) for e in grid])
    # The fixed points exist on the upper side (positive discriminant just below ε0).
    idx = np.nonzero((vals[:-1] < 0) & (vals[1:] >= 0))[0]
    if idx.size == 0:
        return float("nan")
    i = idx[-1]
    return brentq(f, grid[i], grid[i + 1], xtol=1e-12)


# --------------------------------------------------------------------------------------------
# Conservative system: reduction to the energy manifold (eq. A.13)
# --------------------------------------------------------------------------------------------
def u_on_energy(xi_r, E: float, params: TwoLinkParams, branch: int = 1) -> np.ndarray:
    """u_x(ω1, ω2, δ; E) from E = ½u_x² + b u_x + E|_(u_x=0) (eqs. A.9, A.15); branch ±1 picks the root.

    NaN where the energy level is not reachable.
    """
    xi_r = _xi(xi_r, "xi_r", 3)
    p = params.conservative()
    z = np.concatenate((np.zeros(xi_r.shape[:-1] + (1,)), xi_r), axis=-1)
    e0 = energy(z, p)
    b = energy(np.concatenate((np.ones(xi_r.shape[:-1] + (1,)), xi_r), axis=-1), p) - e0 - 0.5
    with np.errstate(invalid="ignore"):
        return -b + branch * np.sqrt(b * b + 2.0 * (E - e0))


def reduced_rhs(xi_r, E: float, params: TwoLinkParams, branch: int = 1) -> np.ndarray:
    """H_r(ξ_r; E) of eq. A.13: (ω1', ω2', δ') on the energy manifold; xi_r shape (..., 3)."""
    xi_r = np.asarray(xi_r, float)
    u = u_on_energy(xi_r, E, params, branch)
    xi = np.concatenate((u[..., None], xi_r), axis=-1)
    return rhs(0.0, xi, params.conservative())[..., 1:]


def reduced_jacobian(xi_r, E: float, params: TwoLinkParams, branch: int = 1, h: float = 1e-6) -> np.ndarray:
    """Jacobian J = ∂H_r/∂ξ_r (3×3) at ξ_r by central differences with relative step h."""
    xi_r = _xi(xi_r, "xi_r", 3)
    steps = h * np.maximum(1.0, np.abs(xi_r))
    pts = np.concatenate((xi_r + np.diag(steps), xi_r - np.diag(steps)))
    H = reduced_rhs(pts, E, params, branch)
    return ((H[:3] - H[3:]) / (2.0 * steps[:, None])).T


def sorted_eigenvalues(J: np.ndarray) -> np.ndarray:
    """Eigenvalues μ1, μ2, ... of J in descending order of real part (ties: larger imaginary first)."""
    mu = np.linalg.eigvals(J)
    return mu[np.lexsort((-mu.imag, -mu.real))]


def straight_eigenvalues(E: float, params: TwoLinkParams, forward: bool = True) -> np.ndarray:
    """Eigenvalues of J at the straight fixed point u_x = ±√(2E) (Fig. 3.2)."""
    _energy_level(E)
    return sorted_eigenvalues(reduced_jacobian(np.zeros(3), E, params, 1 if forward else -1))


@dataclass(frozen=True)
class BuckledPoint:
    """A buckled fixed point ξ* and the eigenvalues μ (descending real part) of J there."""

    xi: np.ndarray
    mu: np.ndarray

    @property
    def stable(self) -> bool:
        """Re μ1 < 0 (up to the finite-difference noise of J)."""
        return bool(self.mu[0].real < 1e-7)


def buckled_points_with_stability(E: float, params: TwoLinkParams) -> list[BuckledPoint]:
    """Buckled fixed points (δ = +δ*) at energy E with the eigenvalues of J (Figs. 3.3-3.4)."""
    out = []
    for xi in buckled_fixed_points(E, params):
        branch = 1 if xi[0] >= 0 else -1
        out.append(BuckledPoint(xi, sorted_eigenvalues(reduced_jacobian(xi[1:], E, params, branch))))
    return out


def natural_frequency(E: float, params: TwoLinkParams) -> float:
    """Im(μ1) at the stable forward buckled fixed point (§3.3.2); NaN if there is none."""
    for bp in buckled_points_with_stability(E, params):
        if bp.xi[0] > 0 and bp.stable:
            return float(abs(bp.mu[0].imag))
    return float("nan")


# --------------------------------------------------------------------------------------------
# Forced dissipative system: T-periodic Poincaré map (eq. 3.14)
# --------------------------------------------------------------------------------------------
def poincare_map(xi, params: TwoLinkParams, n_periods: int = 1, rtol: float = 1e-11, atol: float = 1e-11) -> np.ndarray:
    """P^n(ξ) = ξ(n T) for ξ(0) = xi (eq. 3.14), T = 2π/Ω; xi may be batched (..., 4)."""
    if int(n_periods) != n_periods or n_periods < 1:
        raise ValueError(f"n_periods must be a positive integer, got {n_periods}")
    T = params.period
    tr = integrate(xi, (0.0, n_periods * T), params, t_eval=[n_periods * T], rtol=rtol, atol=atol)
    return tr.y[-1]


def poincare_jacobian(xi, params: TwoLinkParams, h: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """(P(ξ), J_p(ξ)): the map and its 4×4 Jacobian by central differences (step h·max(1, |ξ_i|)).

    The base point and the 8 perturbed points are integrated together as one batch.
    """
    xi = _xi(xi)
    steps = h * np.maximum(1.0, np.abs(xi))
    pts = np.concatenate((xi[None], xi + np.diag(steps), xi - np.diag(steps)))
    Y = poincare_map(pts, params)
    return Y[0], ((Y[1:5] - Y[5:9]) / (2.0 * steps[:, None])).T


@dataclass(frozen=True)
class PeriodicOrbit:
    """A T-periodic limit cycle: fixed point xi of P at phase t = 0 (mod T), the Jacobian jac of
    P there and its multipliers η sorted by decreasing modulus (Fig. 3.7)."""

    xi: np.ndarray
    jac: np.ndarray
    multipliers: np.ndarray
    params: TwoLinkParams

    @property
    def stable(self) -> bool:
        """All |η| < 1."""
        return bool(np.abs(self.multipliers[0]) < 1.0)

    @property
    def turning(self) -> bool:
        """Buckled (turning) cycle: δ stays away from 0 (mean path curved, Fig. 3.6)."""
        return bool(abs(self.xi[3]) > 0.5)


def periodic_orbit(
    xi_guess, params: TwoLinkParams, transient: float = 0.0, tol: float = 1e-9, max_iter: int = 25
) -> PeriodicOrbit:
    """Fixed point of the Poincaré map near xi_guess by damped Newton iteration.

    transient: time (rescaled units) to integrate first, so that the fast shape modes decay and the
    guess lies near the slow (energy) manifold of cycles. The energy direction has a multiplier
    close to 1 (weak damping), so undamped Newton from far away overshoots; steps are halved until
    the residual decreases. Raises RuntimeError if it does not converge.
    """
    xi = _xi(xi_guess, "xi_guess").copy()
    T = params.period
    if transient > 0.0:
        xi = poincare_map(xi, params, n_periods=max(1, round(transient / T)), rtol=1e-9, atol=1e-9)
    Pxi, J = poincare_jacobian(xi, params)
    F = Pxi - xi
    stalls = 0
    for _ in range(max_iter):
        dx = np.linalg.solve(J - np.eye(4), -F)
        lam = 1.0
        while True:
            cand = xi + lam * dx
            Fc = poincare_map(cand, params) - cand
            if np.linalg.norm(Fc) < np.linalg.norm(F):
                stalls = 0
                break
            lam *= 0.5
            if lam < 1e-3:  # no descent: take the short step, give up after a few in a row
                stalls += 1
                if stalls >= 3:
                    raise RuntimeError(f"Poincaré-map Newton iteration stalled near {xi} ({params})")
                break
        xi = cand
        if np.linalg.norm(lam * dx) <= tol * max(1.0, np.linalg.norm(xi)):
            Pxi, J = poincare_jacobian(xi, params)
            eta = np.linalg.eigvals(J)
            return PeriodicOrbit(xi, J, eta[np.argsort(-np.abs(eta))], params)
        Pxi, J = poincare_jacobian(xi, params)
        F = Pxi - xi
    raise RuntimeError(f"Poincaré-map Newton iteration did not converge from {xi_guess} ({params})")


def sample_cycle(orbit: PeriodicOrbit, n: int = 200, n_periods: int = 1) -> np.ndarray:
    """States along the limit cycle over n_periods, shape (n·n_periods + 1, 4) from t = 0."""
    T = orbit.params.period
    t = np.linspace(0.0, n_periods * T, n * n_periods + 1)
    return integrate(orbit.xi, (0.0, t[-1]), orbit.params, t_eval=t).y


def turning_cycle_guess(E: float, params: TwoLinkParams) -> np.ndarray:
    """The stable forward buckled fixed point at energy E, a starting guess for the turning cycle."""
    for bp in buckled_points_with_stability(E, params):
        if bp.xi[0] > 0 and bp.stable:
            return bp.xi
    raise ValueError(f"no stable buckled fixed point at E={E} for eps={params.eps}")


def continue_orbit(orbit: PeriodicOrbit, field: str, values, progress=None) -> dict[float, PeriodicOrbit]:
    """Natural-parameter continuation of a cycle: solve at each value of a parameter field (e.g.
    "A" or "Omega") in turn, each from the previous cycle. Stops at the first value where Newton
    fails (a fold or a jump of branch) and returns the cycles found so far, keyed by value.
    """
    out = {}
    for v in values:
        try:
            orbit = periodic_orbit(orbit.xi, orbit.params.replace(**{field: float(v)}))
        except RuntimeError:
            break
        finally:
            if progress is not None:
                progress(1)
        out[float(v)] = orbit
    return out


@dataclass(frozen=True)
class OmegaSweep:
    """Turning-cycle continuation in Ω (Fig. 3.7): frequencies, multipliers (sorted by modulus),
    fixed points, and the bracketed bounds of the stable range."""

    omega: np.ndarray
    multipliers: np.ndarray
    xi: np.ndarray
    omega_low: float
    omega_high: float


def _stable_turning(xi_guess, params: TwoLinkParams):
    try:
        orb = periodic_orbit(xi_guess, params, max_iter=15)
    except (RuntimeError, np.linalg.LinAlgError):
        return None
    return orb if (orb.stable and orb.turning) else None


def turning_stability_range(
    params: TwoLinkParams, start: PeriodicOrbit, step: float = 0.25, tol: float = 2e-3, max_span: float = 10.0,
    progress=None,
) -> OmegaSweep:
    """Continue the stable turning cycle in Ω from start.params.Omega down and up (eq. 3.14).

    At each bound a real multiplier reaches +1 (a fold of the cycle: past it the cycle is gone and
    Newton fails). The bounds are bracketed by bisection down to tol, using the nearest stable cycle
    as the guess. progress: optional callable(n) called once per Newton solve (e.g. tqdm.update).
    """
    tick = progress or (lambda n=1: None)
    records = {start.params.Omega: start}
    bounds = []
    for direction in (-1.0, 1.0):
        last = start
        while True:
            om = last.params.Omega + direction * step
            if abs(om - start.params.Omega) > max_span or om <= 0.0:
                raise RuntimeError(f"no stability bound within {max_span} of Ω = {start.params.Omega}")
            orb = _stable_turning(last.xi, params.replace(Omega=om))
            tick(1)
            if orb is None:
                break
            records[om] = orb
            last = orb
        lo, hi = last.params.Omega, om  # stable at lo, not at hi
        while abs(hi - lo) > tol:
            mid = 0.5 * (lo + hi)
            orb = _stable_turning(last.xi, params.replace(Omega=mid))
            tick(1)
            if orb is None:
                hi = mid
            else:
                records[mid] = orb
                last, lo = orb, mid
        bounds.append(0.5 * (lo + hi))
    oms = np.array(sorted(records))
    return OmegaSweep(
        omega=oms,
        multipliers=np.array([records[o].multipliers for o in oms]),
        xi=np.array([records[o].xi for o in oms]),
        omega_low=bounds[0],
        omega_high=bounds[1],
    )
