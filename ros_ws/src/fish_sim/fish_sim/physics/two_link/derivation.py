"""Symbolic derivation of the two-link Chaplygin sleigh equations (chapter 3, Appendix A).

The reduced equations N(ξ) ξ' = g(ξ) + f(t) (eq. 3.5) are derived here from first principles with
sympy instead of being transcribed from eqs. 3.6-3.9 / A.2-A.5, whose printed components carry
typesetting errors. Ingredients, all in the dimensional configuration q = (x1, y1, θ1, θ2):

* kinetic energy T = ½ q'ᵀ M(q) q' with the mass matrix of eq. A.1 (its entry M44 is printed as
  m2 (1-ε)² l + I2; dimensional consistency requires l², which is what A.1's structure gives);
* potential V = ½ K δ², δ = θ2 - θ1 (§3.2);
* nonholonomic constraint (3.1): -sin θ1 x1' + cos θ1 y1' - ε l θ1' = 0 (knife edge at P, a distance
  ε l behind the tail's centre of mass (x1, y1));
* Rayleigh function (3.2): ½ (c_u (x1' cos θ1 + y1' sin θ1)² + c_ω θ1'² + c_δ δ'²);
* forcing (3.10): a joint torque A sin Ωt acting on δ, i.e. entering the ω2 (δ) row with a plus sign,
  so that dE/dt = ... + ω2 A sin Ωt (eq. 3.13).

Link masses (§3.2, constant density): m1 = ε m, m2 = (1-ε) m (the print's "m1 = εl/m" read as
"mass proportional to length", m1 + m2 = m). The link inertias stay symbolic (rescaled i1, i2); the
readings of §3.2's inertia formula with γ = 1/12 are in INERTIA_READINGS.

The constrained velocities are parameterised by the quasi-velocities v = (u_x, ω1, ω2), q' = S(q) v,
where u_x is the longitudinal velocity of the knife edge P, ω1 = θ1', ω2 = δ'. Projecting the
Euler-Lagrange equations on S (Lagrange-d'Alembert: Sᵀ Wᵀ = 0 removes the multiplier λ of eq. 3.3)
gives N v' = g + f, which does not depend on (x1, y1, θ1) (verified, not assumed). The §3.2 rescaling
(u' = u/l, A' = A/(m l²), α² = K/(m l²), c' = c_u/m = c_ω/(m l²) = c_δ/(m l²), E' = E/(m l²)) is then
applied and checked to eliminate m and l.

What the derivation shows about the print: g1-g3 agree term by term with eqs. 3.6-3.8; A.1's M44
lacks a factor l; A.3 (N22) lacks the γ r² term that A.4-A.5 carry, and r = 1; the energy of
A.9-A.12 uses half the lever arms of A.1 (ε/2 instead of ε); the inertias inside A.3-A.5 are not
§3.2's formula as printed (see INERTIA_READINGS; the seed's numbers follow A.3-A.5).

Run ``python -m fish_sim.physics.two_link.derivation`` to rewrite ``_generated.py``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import sympy as sp
from sympy.printing.numpy import NumPyPrinter

# Rescaled, dimensionless parameters (§3.2) that stay symbolic in the generated code.
eps, gamma, alpha, c, A, Omega, t = sp.symbols("eps gamma alpha c A Omega t", real=True)
# Reduced state ξ = (u_x, ω1, ω2, δ).
ux, w1, w2, delta = sp.symbols("u_x omega1 omega2 delta", real=True)
XI = (ux, w1, w2, delta)


@dataclass(frozen=True)
class ReducedEquations:
    """Rescaled reduced equations N(ξ) v' = g(ξ) + f(t), v = (u_x, ω1, ω2), δ' = ω2 (eq. 3.5).

    N: 3×3 symmetric inertia-like matrix (A.2); g: 3-vector of gyroscopic, elastic and dissipative
    terms (3.6-3.8); f: forcing (3.10); energy: E' = T + V in ξ (A.8-A.9); rhs: the explicit
    4-vector ξ' = (N⁻¹(g + f), ω2).
    """

    N: sp.Matrix
    g: sp.Matrix
    f: sp.Matrix
    energy: sp.Expr
    rhs: sp.Matrix


def _mass_matrix(q, m, m2, l, I1, I2, e):
    """Mass matrix of eq. A.1 (dimensional), with M44 = m2 (1-ε)² l² + I2."""
    _, _, th1, th2 = q
    s1, c1, s2, c2 = sp.sin(th1), sp.cos(th1), sp.sin(th2), sp.cos(th2)
    a, b = e * l, (1 - e) * l  # tail CoM -> joint, joint -> head CoM
    return sp.Matrix(
        [
            [m, 0, -m2 * a * s1, -m2 * b * s2],
            [0, m, m2 * a * c1, m2 * b * c2],
            [-m2 * a * s1, m2 * a * c1, m2 * a**2 + I1, m2 * a * b * sp.cos(th2 - th1)],
            [-m2 * b * s2, m2 * b * c2, m2 * a * b * sp.cos(th2 - th1), m2 * b**2 + I2],
        ]
    )


# Rescaled link inertias I1' = I1/(m l²), I2' = I2/(m l²): free symbols of the generated code, so
# that the reading of §3.2's inertia formulas is a run-time choice (see model.link_inertias).
i1, i2 = sp.symbols("i1 i2", positive=True)
#: Readings of the link inertias, in rescaled units, as functions of ε and γ.
#: "appendix": the inertias that the printed N of eqs. A.3-A.5 contains (with r = 1 and the γ r²
#: term that the print drops from N22 restored): I' = γ m' (16 L² + 1) = 4γ m' ((2L)² + 1/4) with
#: L = ε, 1-ε. This is §3.2's formula applied to the links of eq. A.1, whose centres of mass lie
#: ε l from each end of the tail (P and joint), i.e. links of length 2εl and 2(1-ε)l.
#: "section_3_2": §3.2's formula taken literally, I1' = 4γ ε (ε² + 1/4), I2' = 4γ (1-ε)((1-ε)² + 1/4).
INERTIA_READINGS = {
    "appendix": (
        gamma * eps * (16 * eps**2 + 1),
        gamma * (1 - eps) * (16 * (1 - eps) ** 2 + 1),
    ),
    "section_3_2": (
        4 * gamma * eps * (eps**2 + sp.Rational(1, 4)),
        4 * gamma * (1 - eps) * ((1 - eps) ** 2 + sp.Rational(1, 4)),
    ),
}


def _check(ok: bool, message: str) -> None:
    """A derivation invariant (kept under python -O, unlike assert)."""
    if not ok:
        raise RuntimeError(f"derivation check failed: {message}")


def _eliminate_heading(expr: sp.Expr, th1: sp.Symbol) -> sp.Expr:
    """Expand the trigonometry of θ1 and δ and reduce modulo sin²θ1 + cos²θ1 = 1.

    The remainder is the canonical form; for the reduced equations it no longer contains θ1,
    which derive() then checks (a cheap, exact replacement for trigsimp).
    """
    s1, c1 = sp.symbols("s1 c1", real=True)
    e = sp.expand(sp.expand_trig(sp.expand(expr))).subs({sp.sin(th1): s1, sp.cos(th1): c1})
    rem = sp.reduced(e, [s1**2 + c1**2 - 1], s1, c1)[1]
    return sp.expand(rem.subs({s1: sp.sin(th1), c1: sp.cos(th1)}))


@functools.lru_cache(maxsize=1)
def derive() -> ReducedEquations:
    """Derive the rescaled reduced equations (eq. 3.5) from the Lagrangian; cached.

    The result depends on eps, i1, i2 (rescaled link inertias), alpha, c, A, Omega only.
    """
    m, l, K, cu, cw, cd, Ad = sp.symbols("m l K c_u c_omega c_delta A_d", positive=True)
    m1, m2, I1, I2 = sp.symbols("m1 m2 I1 I2", positive=True)
    x1, y1, th1, th2 = sp.symbols("x1 y1 theta1 theta2", real=True)
    q = sp.Matrix([x1, y1, th1, th2])
    qd = sp.Matrix(sp.symbols("xd1 yd1 thd1 thd2", real=True))
    qdd = sp.Matrix(sp.symbols("xdd1 ydd1 thdd1 thdd2", real=True))
    U, W1, W2 = sp.symbols("U W1 W2", real=True)  # dimensional quasi-velocities
    v = sp.Matrix([U, W1, W2])
    vd = sp.Matrix(sp.symbols("Ud W1d W2d", real=True))

    M = _mass_matrix(q, m, m2, l, I1, I2, eps)
    T = (qd.T * M * qd)[0] / 2
    V = K * (th2 - th1) ** 2 / 2
    L = T - V
    R = (cu * (qd[0] * sp.cos(th1) + qd[1] * sp.sin(th1)) ** 2 + cw * qd[2] ** 2 + cd * (qd[3] - qd[2]) ** 2) / 2
    # Joint torque A sin Ωt on δ = θ2 - θ1: generalised forces (-τ, +τ) on (θ1, θ2), the sign
    # convention of eqs. 3.10 and 3.13 (dE/dt contains +ω2 A sin Ωt).
    tau = Ad * sp.sin(Omega * t)
    Q = sp.Matrix([0, 0, -tau, tau])

    # Euler-Lagrange: d/dt(∂L/∂q') - ∂L/∂q + ∂R/∂q' - Q = Wᵀ λ, d/dt by the chain rule.
    p = sp.Matrix([sp.diff(L, s) for s in qd])
    EL = sp.Matrix(
        [
            sum(sp.diff(p[i], q[j]) * qd[j] + sp.diff(p[i], qd[j]) * qdd[j] for j in range(4))
            - sp.diff(L, q[i])
            + sp.diff(R, qd[i])
            - Q[i]
            for i in range(4)
        ]
    )

    # Constraint (3.1), W q' = 0, and a basis S of its null space: q' = S v.
    Wc = sp.Matrix([[-sp.sin(th1), sp.cos(th1), -eps * l, 0]])
    S = sp.Matrix(
        [
            [sp.cos(th1), -eps * l * sp.sin(th1), 0],
            [sp.sin(th1), eps * l * sp.cos(th1), 0],
            [0, 1, 0],
            [0, 1, 1],
        ]
    )
    _check(sp.simplify(Wc * S) == sp.zeros(1, 3), "S does not span the constraint's null space")
    Sdot = sum((sp.diff(S, q[j]) * (S * v)[j] for j in range(4)), sp.zeros(4, 3))
    subs_vel = dict(zip(qd, S * v))
    subs_acc = dict(zip(qdd, S * vd + Sdot * v))
    # Lagrange-d'Alembert: project on S, which annihilates the constraint force Wᵀ λ.
    red = (S.T * EL).subs(subs_acc).subs(subs_vel)
    red = red.subs(th2, th1 + delta)
    red = sp.Matrix([_eliminate_heading(r, th1) for r in red])
    # Symmetry reduction: the equations must not depend on the group variables (x1, y1, θ1).
    for r in red:
        _check(not (r.free_symbols & {x1, y1, th1}), "reduced equations depend on the group")
    N_dim = red.jacobian(vd)
    rest = sp.expand(red - N_dim * vd)  # N v' + rest = 0  =>  g + f = -rest
    E_dim = sp.expand(T.subs(subs_vel).subs(th2, th1 + delta) + K * delta**2 / 2)
    E_dim = _eliminate_heading(E_dim, th1)

    # §3.2 link properties and rescaling; rows are divided by their units (m l for the u-row,
    # m l² for the ω-rows) and the result must be free of m and l.
    phys = {
        m1: eps * m,
        m2: (1 - eps) * m,
        I1: i1 * m * l**2,
        I2: i2 * m * l**2,
        K: alpha**2 * m * l**2,
        cu: c * m,
        cw: c * m * l**2,
        cd: c * m * l**2,
        Ad: A * m * l**2,
        U: ux * l,
        W1: w1,
        W2: w2,
    }
    # v' rescales like v: U' = l u_x'.
    col_scale = sp.diag(l, 1, 1)
    row_scale = sp.diag(1 / (m * l), 1 / (m * l**2), 1 / (m * l**2))
    # Every term is a monomial in m and l, so expansion cancels the units exactly.
    N = (row_scale * N_dim.subs(phys) * col_scale).applyfunc(sp.expand)
    gf = (-row_scale * rest.subs(phys)).applyfunc(sp.expand)
    energy = sp.expand(E_dim.subs(phys) / (m * l**2))
    for e in list(N) + list(gf) + [energy]:
        _check(not (e.free_symbols & {m, l}), "rescaling left m or l behind")
    N = N.applyfunc(lambda e: sp.collect(sp.expand(e), [sp.cos(delta), sp.sin(delta)]))
    f = gf.applyfunc(lambda e: e.coeff(sp.sin(Omega * t)) * sp.sin(Omega * t))
    g = (gf - f).applyfunc(sp.expand)
    _check(not (g.free_symbols & {A, t}), "forcing left in g")
    vdot = N.LUsolve(g + f)
    rhs = sp.Matrix([vdot[0], vdot[1], vdot[2], w2])
    return ReducedEquations(N=N, g=g, f=f, energy=energy, rhs=rhs)


_HEADER = '''"""Generated by fish_sim.physics.two_link.derivation -- do not edit by hand.

Rescaled reduced equations of the two-link Chaplygin sleigh (eq. 3.5): state ξ = (u_x, ω1, ω2, δ),
parameters eps (tail length fraction ε), i1, i2 (rescaled link inertias), alpha (rescaled stiffness α),
c (equal rescaled damping), A, Omega (joint torque A sin Ωt). All functions broadcast over numpy arrays.
"""

import numpy as np
from numpy import cos, sin


'''


def _rename(expr):
    return expr.subs({ux: sp.Symbol("u"), w1: sp.Symbol("w1"), w2: sp.Symbol("w2"), delta: sp.Symbol("d")})


def emit_code() -> str:
    """Return the source of ``_generated.py`` (numpy code for rhs, N, g, energy)."""
    eq = derive()
    names = ("u", "w1", "w2", "d")

    def fn(name, doc, args, exprs, shape=None):
        exprs = [_rename(e) for e in exprs]
        reps, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("x"), optimizations="basic")
        printer = NumPyPrinter({"fully_qualified_modules": False})
        body = [f"    {sym} = {printer.doprint(e)}" for sym, e in reps]
        body += [f"    r{i} = {printer.doprint(e)}" for i, e in enumerate(reduced)]
        # Unpack only the state components the expressions use (u always: it fixes the shape).
        used = set().union(*(e.free_symbols for e in exprs)) | {sp.Symbol("u")}
        unpack = [f"    {n} = xi[..., {i}]" for i, n in enumerate(names) if sp.Symbol(n) in used]
        items = ", ".join(f"r{i} + z" for i in range(len(exprs)))
        out = f"np.stack(({items},), axis=-1)" if len(exprs) > 1 else "r0 + z"
        if shape is not None:
            out += f".reshape(u.shape + {shape})"
        lines = [f"def {name}({args}):", f'    """{doc}"""', *unpack, "    z = np.zeros_like(u)", *body,
                 f"    return {out}"]
        return "\n".join(lines) + "\n"

    parts = [
        fn("rhs", "ξ' = (N⁻¹(g + f), ω2) of eq. 3.5 at time t; xi has shape (..., 4).",
           "t, xi, eps, i1, i2, alpha, c, A, Omega", list(eq.rhs)),
        fn("inertia", "Inertia-like matrix N(ξ) of eq. 3.5 / A.2 on (u_x, ω1, ω2); shape (..., 3, 3).",
           "xi, eps, i1, i2", list(eq.N), shape=(3, 3)),
        fn("forces", "g(ξ) of eqs. 3.6-3.8 (gyroscopic, elastic, dissipative); shape (..., 3).",
           "xi, eps, i1, i2, alpha, c", list(eq.g)),
        fn("energy", "Rescaled energy E' = T + V of eqs. A.8-A.9; shape (...).",
           "xi, eps, i1, i2, alpha", [eq.energy]),
    ]
    return _HEADER + "\n\n".join(parts)


GENERATED_PATH = Path(__file__).with_name("_generated.py")


def main() -> None:
    """Rewrite ``_generated.py`` from the derivation."""
    GENERATED_PATH.write_text(emit_code())
    print(f"wrote {GENERATED_PATH}")


if __name__ == "__main__":
    main()
