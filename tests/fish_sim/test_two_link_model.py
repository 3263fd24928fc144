"""Two-link sleigh model: energy balance (eqs. 3.11, 3.13), validation, simulator stepping."""

import math

import numpy as np
import pytest

from fish_sim.physics.two_link import model
from fish_sim.physics.two_link.model import TwoLinkParams


def test_energy_is_conserved_without_damping_and_forcing():
    p = TwoLinkParams(eps=0.15)
    xi0 = np.array([12.0, 8.0, -3.0, 0.8])
    tr = model.integrate(xi0, (0.0, 20.0), p, t_eval=np.linspace(0.0, 20.0, 401))
    E = model.energy(tr.y, p)
    assert np.max(np.abs(E - E[0])) / E[0] < 1e-9
    # The motion is not trivial: the shape and the heading rate change a lot.
    assert np.ptp(tr.y[:, 3]) > 0.5 and np.ptp(tr.y[:, 1]) > 5.0


@pytest.mark.parametrize("reading", ["appendix", "section_3_2"])
def test_energy_rate_is_eq_3_13(reading):
    """dE/dt along the vector field = -c(u² + ω1² + ω2²) + ω2 A sin Ωt at random states."""
    p = TwoLinkParams(eps=0.2, c=0.3, A=1.7, Omega=5.0, inertia_reading=reading)
    rng = np.random.default_rng(0)
    h = 1e-6
    for _ in range(5):
        xi, t = rng.normal(size=4) * [4, 3, 3, 1], rng.random()
        dxi = model.rhs(t, xi, p)
        dE = (model.energy(xi + h * dxi, p) - model.energy(xi - h * dxi, p)) / (2 * h)
        assert dE == pytest.approx(model.power(t, xi, p), rel=1e-6, abs=1e-6)


def test_kinetic_energy_is_positive_definite():
    p = TwoLinkParams(eps=0.3)
    xi = np.random.default_rng(2).normal(size=(50, 4))
    assert np.all(np.linalg.eigvalsh(model.inertia_matrix(xi, p)) > 0)


@pytest.mark.parametrize(
    "field,value",
    [("eps", 0.0), ("eps", 1.0), ("eps", math.nan), ("gamma", -1.0), ("alpha", math.inf), ("c", -0.1),
     ("A", math.nan), ("Omega", -2.0), ("inertia_reading", "book")],
)
def test_invalid_parameters_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        TwoLinkParams(**{field: value})


def test_replace_validates_again():
    with pytest.raises(ValueError, match="eps"):
        TwoLinkParams().replace(eps=2.0)


def test_non_finite_state_is_rejected():
    with pytest.raises(ValueError, match="xi0"):
        model.integrate([1.0, math.nan, 0.0, 0.0], (0.0, 1.0), TwoLinkParams())
    with pytest.raises(ValueError, match="dt"):
        model.step(np.zeros(7), 0.0, math.inf, TwoLinkParams())


def test_rk4_step_matches_the_adaptive_integration_and_respects_the_knife_edge():
    p = TwoLinkParams(eps=0.15, c=0.001, A=1.0, Omega=21.0)
    s0 = model.initial_state([10.0, 5.0, 0.0, 1.0], x=1.0, y=-2.0, theta1=0.3)
    t_end = 1.0
    s = s0.copy()
    for k in range(50):
        s = model.step(s, k * 0.02, 0.02, p)
    ref = model.integrate_full(s0, (0.0, t_end), p, t_eval=np.linspace(0.0, t_end, 2001))
    np.testing.assert_allclose(s, ref.y[-1], rtol=1e-7, atol=1e-7)
    # P moves only along the tail: x' sin θ1 - y' cos θ1 = 0 (constraint 3.1 at P).
    cfg = model.configuration(ref.y, p)
    dt = ref.t[1] - ref.t[0]
    vx, vy = np.gradient(cfg.x, dt), np.gradient(cfg.y, dt)
    lateral = vx * np.sin(cfg.theta1) - vy * np.cos(cfg.theta1)
    assert np.max(np.abs(lateral[5:-5])) < 1e-5 * np.max(np.abs(ref.y[:, model.UX]))
    # Link angles and rates.
    np.testing.assert_allclose(cfg.theta2 - cfg.theta1, ref.y[:, model.DELTA])
    np.testing.assert_allclose(np.gradient(cfg.theta2, dt)[5:-5], cfg.omega2[5:-5], rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(np.hypot(cfg.joint_x - cfg.x, cfg.joint_y - cfg.y), 2 * p.eps)
    np.testing.assert_allclose(np.hypot(cfg.head_x - cfg.joint_x, cfg.head_y - cfg.joint_y), 2 * (1 - p.eps))


def test_batched_integration_equals_single_runs():
    p = TwoLinkParams(eps=0.15, c=0.01, A=0.5, Omega=10.0)
    xi0 = np.array([[5.0, 1.0, 0.0, 0.2], [-3.0, 0.0, 2.0, -0.5]])
    batch = model.integrate(xi0, (0.0, 2.0), p, t_eval=[2.0]).y[-1]
    for k in range(2):
        single = model.integrate(xi0[k], (0.0, 2.0), p, t_eval=[2.0]).y[-1]
        np.testing.assert_allclose(batch[k], single, rtol=1e-8, atol=1e-8)
