"""Fixed points (eq. 3.12), the ε existence bound, energy-manifold eigenvalues and limit cycles."""

import math

import numpy as np
import pytest

from fish_sim.physics.two_link import analysis, model
from fish_sim.physics.two_link.model import EPS_MAX_BUCKLED, TwoLinkParams


@pytest.fixture(scope="module")
def turning_A1():
    """The turning cycle at A = 1, Ω = 21, ε = 0.15, c = 0.001 (Fig. 3.6), found from E = 300."""
    p = TwoLinkParams(eps=0.15, c=0.001, A=1.0, Omega=21.0)
    return analysis.periodic_orbit(analysis.turning_cycle_guess(300.0, p), p, transient=20.0)


def test_straight_fixed_points_are_equilibria_at_energy_E():
    p = TwoLinkParams(eps=0.15)
    for E in (10.0, 300.0):
        pts = analysis.straight_fixed_points(E)
        np.testing.assert_allclose(pts[:, 0], [math.sqrt(2 * E), -math.sqrt(2 * E)])
        np.testing.assert_allclose(model.rhs(0.0, pts, p), 0.0, atol=1e-12)
        np.testing.assert_allclose(model.energy(pts, p), E)


def test_forward_straight_motion_is_stable_and_backward_unstable():
    """Fig. 3.2: Re μ1 < 0 at u_x = +√(2E), > 0 at u_x = -√(2E)."""
    p = TwoLinkParams(eps=0.15)
    for E in (5.0, 300.0, 900.0):
        assert analysis.straight_eigenvalues(E, p, forward=True)[0].real < 0
        assert analysis.straight_eigenvalues(E, p, forward=False)[0].real > 0


def test_buckled_angle_is_eq_3_12_and_zeroes_g1_g2_for_any_speed():
    eps = 0.15
    d = analysis.buckled_angle(eps)
    assert math.cos(d) == pytest.approx(eps * (eps - 2) / (eps - 1) ** 2)
    p = TwoLinkParams(eps=eps)
    rng = np.random.default_rng(3)
    xi = np.column_stack((rng.normal(size=6) * 10, rng.normal(size=6) * 10, np.zeros(6), np.full(6, d)))
    g = model.forces(xi, p)
    np.testing.assert_allclose(g[:, :2], 0.0, atol=1e-12)
    assert np.all(np.abs(g[:, 2]) > 1e-3)  # g3 is what selects (u_x, ω1)


def test_buckled_fixed_points_exist_only_below_one_minus_one_over_root_two():
    assert EPS_MAX_BUCKLED == pytest.approx(1 - 1 / math.sqrt(2))
    assert analysis.buckled_angle(EPS_MAX_BUCKLED - 1e-9) == pytest.approx(math.pi, abs=1e-3)
    for eps in (EPS_MAX_BUCKLED, 0.3, 0.5):
        with pytest.raises(ValueError, match="eps"):
            analysis.buckled_angle(eps)
        with pytest.raises(ValueError, match="eps"):
            analysis.buckled_fixed_points(300.0, TwoLinkParams(eps=eps))


def test_buckled_fixed_points_are_equilibria_on_the_energy_level():
    p = TwoLinkParams(eps=0.15)
    pts = analysis.buckled_fixed_points(300.0, p)
    assert pts.shape == (4, 4)
    np.testing.assert_allclose(model.rhs(0.0, pts, p), 0.0, atol=1e-9)
    np.testing.assert_allclose(model.energy(pts, p), 300.0, rtol=1e-12)
    # Forward pair and their mirror images -(u_x, ω1).
    np.testing.assert_allclose(pts[2:, :2], -pts[:2, :2], rtol=1e-12)


def test_buckled_points_annihilate_at_eps_l():
    """Fig. 3.3: four buckled points above ε_l(E), none below; ε_l decreases with E."""
    p = TwoLinkParams()
    el = [analysis.eps_lower_bound(E, p) for E in (100.0, 400.0)]
    assert 0 < el[1] < el[0] < EPS_MAX_BUCKLED
    assert analysis.buckled_fixed_points(100.0, p.replace(eps=el[0] * 1.01)).shape[0] == 4
    assert analysis.buckled_fixed_points(100.0, p.replace(eps=el[0] * 0.99)).shape[0] == 0


def test_one_forward_buckled_point_is_stable_with_an_oscillation():
    """§3.3.1: of the two forward buckled points only one is stable, with complex μ1."""
    p = TwoLinkParams(eps=0.15)
    pts = analysis.buckled_points_with_stability(300.0, p)
    forward = [bp for bp in pts if bp.xi[0] > 0]
    assert [bp.stable for bp in forward].count(True) == 1
    assert not any(bp.stable for bp in pts if bp.xi[0] < 0)
    stable = next(bp for bp in forward if bp.stable)
    assert abs(stable.mu[0].imag) > 1.0
    assert analysis.natural_frequency(300.0, p) == pytest.approx(abs(stable.mu[0].imag))


def test_reduced_jacobian_agrees_with_the_full_jacobian_on_the_energy_manifold():
    """J of the reduced field equals the full 4×4 Jacobian restricted to the energy tangent plane."""
    p = TwoLinkParams(eps=0.15)
    xi = np.array([15.0, 4.0, 1.0, 0.6])
    E = float(model.energy(xi, p))
    h = 1e-6
    Jf = np.array([(model.rhs(0, xi + h * ei, p) - model.rhs(0, xi - h * ei, p)) / (2 * h) for ei in np.eye(4)]).T
    gE = np.array([(model.energy(xi + h * ei, p) - model.energy(xi - h * ei, p)) / (2 * h) for ei in np.eye(4)])
    du = -gE[1:] / gE[0]  # ∂u_x/∂ξ_r at constant E
    expected = Jf[1:, 1:] + np.outer(Jf[1:, 0], du)
    np.testing.assert_allclose(analysis.reduced_jacobian(xi[1:], E, p), expected, rtol=1e-5, atol=1e-5)


def test_turning_limit_cycle_is_a_stable_fixed_point_of_the_poincare_map(turning_A1):
    orb = turning_A1
    p = orb.params
    np.testing.assert_allclose(analysis.poincare_map(orb.xi, p), orb.xi, atol=1e-7)
    assert orb.turning and orb.stable
    # Liouville: det J_p = exp(∮ div F dt), div F by central differences along the cycle.
    n, h = 400, 1e-6
    cyc = analysis.sample_cycle(orb, n=n)
    t = np.linspace(0.0, p.period, n + 1)
    div = sum(
        (model.rhs(t, cyc + h * ei, p)[:, i] - model.rhs(t, cyc - h * ei, p)[:, i]) / (2 * h)
        for i, ei in enumerate(np.eye(4))
    )
    integral = np.trapezoid(div, t)
    # (the smallest multiplier, ~5e-8, limits the finite-difference accuracy of det J_p)
    assert np.log(abs(np.linalg.det(orb.jac))) == pytest.approx(integral, rel=1e-2)


def _dominant(signal: np.ndarray, n_periods: int) -> int:
    """Index of the largest non-zero Fourier harmonic, in multiples of the forcing frequency."""
    spec = np.abs(np.fft.rfft(signal - signal.mean()))
    return int(np.argmax(spec[1:]) + 1) / n_periods


def test_straight_limit_cycle_has_zero_mean_turning_and_u_at_twice_the_frequency():
    """Fig. 3.5: δ oscillates about 0, ω1 averages to 0, u_x oscillates at 2Ω (figure-8 in u-ω1)."""
    p = TwoLinkParams(eps=0.15, c=0.001, A=1.0, Omega=21.0)
    orb = analysis.periodic_orbit([15.0, 0.0, 0.0, 0.0], p, transient=20.0)
    assert orb.stable and not orb.turning
    cyc = analysis.sample_cycle(orb, n=256, n_periods=4)[:-1]
    assert abs(cyc[:, 1].mean()) < 1e-6 * np.ptp(cyc[:, 1])
    assert abs(cyc[:, 3].mean()) < 1e-6
    assert _dominant(cyc[:, 1], 4) == 1 and _dominant(cyc[:, 0], 4) == 2
    # Mean power balance over a period (eq. 3.13): damping loss = forcing input.
    t = np.linspace(0.0, p.period, 257)
    one = analysis.sample_cycle(orb, n=256)
    assert np.trapezoid(model.power(t, one, p), t) == pytest.approx(0.0, abs=1e-6)


def test_turning_cycle_loses_stability_through_a_real_multiplier_near_omega_18_7(turning_A1):
    """Fig. 3.7: continuing the A = 1 turning cycle down in Ω, |η1| → 1 (real) before Ω = 18.5."""
    orb = turning_A1
    p = orb.params
    eta1 = [abs(orb.multipliers[0])]
    for om in (20.0, 19.0, 18.75):
        orb = analysis.periodic_orbit(orb.xi, p.replace(Omega=om))
        assert orb.stable and orb.turning
        eta1.append(abs(orb.multipliers[0]))
    assert np.all(np.diff(eta1) > 0) and eta1[-1] > 0.99
    assert abs(orb.multipliers[0].imag) < 1e-9
    with pytest.raises(RuntimeError):
        analysis.periodic_orbit(orb.xi, p.replace(Omega=18.5), max_iter=8)


def test_continuation_in_amplitude_raises_the_turning_cycle_energy(turning_A1):
    """Fig. 3.6: the turning cycles grow in energy with the forcing amplitude."""
    orb = turning_A1
    got = analysis.continue_orbit(orb, "A", (1.2, 1.4))
    assert sorted(got) == [1.2, 1.4]
    energies = [float(model.energy(o.xi, o.params)) for o in (orb, got[1.2], got[1.4])]
    assert energies[0] < energies[1] < energies[2]
    assert all(o.turning and o.stable for o in got.values())
