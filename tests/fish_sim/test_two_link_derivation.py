"""The two-link sleigh derivation (Appendix A): generated code is up to date, N and g as printed."""

import numpy as np
import pytest

sp = pytest.importorskip("sympy")

from fish_sim.physics.two_link import _generated, derivation  # noqa: E402

e, gm, al, cc = derivation.eps, derivation.gamma, derivation.alpha, derivation.c
u, w1, w2, d = derivation.XI


@pytest.fixture(scope="module")
def eq():
    return derivation.derive()


def test_generated_code_is_what_the_derivation_emits():
    assert derivation.emit_code() == derivation.GENERATED_PATH.read_text()


def test_generated_rhs_solves_the_derived_system(eq):
    """ξ' from the generated code satisfies N v' = g + f, evaluated from the sympy expressions."""
    rng = np.random.default_rng(1)
    args = (e, derivation.i1, derivation.i2, al, cc, derivation.A, derivation.Omega, derivation.t)
    N = sp.lambdify((u, w1, w2, d, *args), eq.N)
    gf = sp.lambdify((u, w1, w2, d, *args), eq.g + eq.f)
    for _ in range(5):
        xi = rng.normal(size=4) * [5, 3, 3, 1]
        par = (0.1 + 0.3 * rng.random(), rng.random(), rng.random(), 3.0, 0.1, 0.7, 21.0, rng.random())
        dxi = _generated.rhs(par[-1], xi, *par[:-1])
        lhs = np.array(N(*xi, *par), float) @ dxi[:3]
        np.testing.assert_allclose(lhs, np.array(gf(*xi, *par), float).ravel(), rtol=1e-10, atol=1e-10)
        assert dxi[3] == xi[2]


def test_gyroscopic_terms_match_eqs_3_6_to_3_8(eq):
    """g1-g3 as derived equal the printed eqs. 3.6-3.8 (with c_u = c_ω = c_δ = c)."""
    g1 = (w1 + w2) ** 2 * (e - 1) ** 2 * sp.cos(d) + (2 - e) * e * w1**2 - cc * u
    g2 = (
        2 * e * w2 * (2 * w1 + w2) * (e - 1) ** 2 * sp.sin(d)
        - w1 * u * (e - 1) ** 2 * sp.cos(d)
        + (e - 2) * w1 * u * e
        - cc * w1
    )
    g3 = -w1 * u * (e - 1) ** 2 * sp.cos(d) - 2 * w1**2 * e * (e - 1) ** 2 * sp.sin(d) - al**2 * d - w2 * cc
    for derived, printed in zip(eq.g, (g1, g2, g3)):
        assert sp.expand(derived - printed) == 0
    assert sp.simplify(eq.f[2] - derivation.A * sp.sin(derivation.Omega * derivation.t)) == 0


def test_inertia_matrix_matches_a2_to_a5_with_the_appendix_inertias(eq):
    """With the "appendix" inertias, N is the printed A.2-A.5 for r = 1, with γr² restored in N22."""
    i1e, i2e = derivation.INERTIA_READINGS["appendix"]
    N = eq.N.subs({derivation.i1: i1e, derivation.i2: i2e})
    s, c = sp.sin(d), sp.cos(d)
    r = 1
    n22 = 4 * e * (e - 1) ** 2 * c - 4 * e**3 + (48 * gm + 7) * e**2 + (-48 * gm - 3) * e + 16 * gm + 1 + gm * r**2
    n23 = -(e - 1) * (16 * e**2 * gm - 2 * e**2 * c - 32 * e * gm + 2 * e * c + e**2 + gm * r**2 + 16 * gm - 2 * e + 1)
    n33 = -(e - 1) * (16 * e**2 * gm + e**2 - 32 * e * gm - 2 * e + gm * r**2 + 16 * gm + 1)
    printed = sp.Matrix([[1, -s * (e - 1) ** 2, -s * (e - 1) ** 2], [-s * (e - 1) ** 2, n22, n23], [-s * (e - 1) ** 2, n23, n33]])
    assert sp.simplify(N - printed) == sp.zeros(3, 3)


def test_energy_is_the_kinetic_form_of_n_plus_the_spring(eq):
    v = sp.Matrix([u, w1, w2])
    assert sp.expand(eq.energy - ((v.T * eq.N * v)[0] / 2 + al**2 * d**2 / 2)) == 0
    assert eq.N == eq.N.T
