"""Symbolic identity checks (internal): eqs 15, 31, 34 on the model, and the chain-rule
identities eqs 28, 29, 30, 38, 40, 47 for abstract J and beta' (any C2 functions).

For the abstract checks two coordinates ``t1, t2`` suffice: every entry of a gradient or of a
Hessian involves at most two coordinates, so an identity between entries that holds for two
holds for all. After differentiation the derivatives are replaced by plain symbols (``j, j1,
j12, b, b1, ...``) and the critical-point condition of eq 38/40 is substituted.
"""

from __future__ import annotations

import sympy as sp

from canav_verify.symbolic._identity_verdicts import IdentityCheck, symbolic_verdict
from canav_verify.symbolic._statements import NOTES, STATEMENTS
from canav_verify.symbolic.model import build_model
from canav_verify.symbolic.spec import ModelSpec

t1, t2 = sp.symbols("t1 t2", real=True)
k = sp.Symbol("kappa", positive=True)
Jf = sp.Function("J", positive=True)(t1, t2)
bf = sp.Function("beta", positive=True)(t1, t2)
j, b = sp.symbols("j b", positive=True)
j1, j2, b1, b2, j11, j12, j22, b11, b12, b22 = sp.symbols(
    "j1 j2 b1 b2 j11 j12 j22 b11 b12 b22", real=True)


def _plain(e):
    """Replace J, beta and their derivatives by plain symbols."""
    e = e.subs({sp.Derivative(Jf, t1, t2): j12, sp.Derivative(Jf, (t1, 2)): j11,
                sp.Derivative(Jf, (t2, 2)): j22, sp.Derivative(bf, t1, t2): b12,
                sp.Derivative(bf, (t1, 2)): b11, sp.Derivative(bf, (t2, 2)): b22})
    e = e.subs({sp.Derivative(Jf, t1): j1, sp.Derivative(Jf, t2): j2,
                sp.Derivative(bf, t1): b1, sp.Derivative(bf, t2): b2})
    return e.subs({Jf: j, bf: b})


def _undecided(eq):
    return IdentityCheck(eq, STATEMENTS[eq], "symbolic", "undecided", None,
                         NOTES[eq] + " (simplify did not reach 0; see the numeric check)")


def _decide(diffs, eq, note=None):
    res = symbolic_verdict(diffs, equation=eq, statement=STATEMENTS[eq],
                           note=note or NOTES[eq])
    return res if res is not None else _undecided(eq)


def eq15() -> IdentityCheck:
    r = sp.Symbol("r", nonnegative=True)
    d, nu = sp.symbols("d nu", positive=True)
    pw = sp.Piecewise((nu * (d - r) ** 3, r < d), (0, True))
    mx = nu * sp.Max(0, d - r) ** 3
    return _decide([sp.piecewise_fold((pw - mx).rewrite(sp.Piecewise))], "eq 15")


def eq28() -> IdentityCheck:
    D = Jf**k + bf
    phi = Jf / D ** (1 / k)
    diffs = []
    for t in (t1, t2):
        rhs = (k * bf * sp.diff(Jf, t) - Jf * sp.diff(bf, t)) / (k * D ** (1 + 1 / k))
        diffs.append(sp.diff(phi, t) - rhs)
        # at q_d: J = 0 and grad J = 0 make the numerator 0 (beta' > 0 keeps D > 0)
        diffs.append(_plain(rhs).subs({j1: 0, j2: 0}).subs(j, 0))
    return _decide(diffs, "eq 28", NOTES["eq 28"] + " Decided for abstract C2 J >= 0, beta' > 0.")


def eq29() -> IdentityCheck:
    # kappa > 1; at q_d: grad J = 0 first (kills kappa (kappa-1) J^(kappa-2) J_a J_b), then J = 0
    kk = 1 + sp.Symbol("k_minus_1", positive=True)
    D = Jf**kk + bf
    phi = Jf / D ** (1 / kk)
    diffs = []
    for ta, tb, jab in ((t1, t1, j11), (t1, t2, j12), (t2, t2, j22)):
        e = _plain(sp.diff(phi, ta, tb)).subs({j1: 0, j2: 0})
        e = sp.powsimp(sp.expand(e), force=True).subs(j, 0)
        diffs.append(e - b ** (-1 / kk) * jab)
    return _decide(diffs, "eq 29", "At global minima q_d of J (J = 0, grad J = 0). Decided for "
                   "abstract C2 J, beta' > 0 and kappa > 1 (the PSD claim follows from "
                   "hess J >= 0 at q_d; see the numeric check).")


def eq30() -> IdentityCheck:
    D = Jf**k + bf
    phi = Jf / D ** (1 / k)
    diffs = []
    for t, bt in ((t1, b1), (t2, b2)):
        diffs.append(_plain(sp.diff(phi, t)).subs(b, 0) - (-(j ** -k) / k * bt))
    # grad beta' = bar-beta grad beta'_ij where beta'_ij = 0 (product rule)
    bij = sp.Function("beta_ij", positive=True)(t1, t2)
    bbar = sp.Function("betabar", positive=True)(t1, t2)
    dij = sp.Symbol("dbeta_ij", real=True)
    for t in (t1, t2):
        e = sp.diff(bij * bbar, t).subs(sp.Derivative(bij, t), dij).subs(bij, 0)
        diffs.append(e - bbar * dij)
    return _decide(diffs, "eq 30", "At a boundary point where beta'_ij = 0 and J > 0 (Lemma 3). "
                   "Decided for abstract C2 J > 0, beta' >= 0 (the '!= 0' part needs "
                   "grad beta'_ij = 2 (q_i - q_j) != 0 and the other factors > 0; see the "
                   "numeric check).")


def eq47() -> IdentityCheck:
    # t1 is a coordinate of x, t2 one of q; beta' depends on q only
    bq = sp.Function("beta", positive=True)(t2)
    D = Jf**k + bq
    phi = Jf / D ** (1 / k)
    rhs = bq * sp.diff(Jf, t1) / D ** (1 + 1 / k)
    return _decide([sp.diff(phi, t1) - rhs], "eq 47",
                   NOTES["eq 47"] + " Decided for abstract C2 J, beta'(q) > 0.")


def _critical(e):
    """Substitute the critical-point condition ``dJ = J dbeta / (kappa beta)`` (eq 28 = 0)."""
    return e.subs({j1: j * b1 / (k * b), j2: j * b2 / (k * b)})


def eq38() -> IdentityCheck:
    D = Jf**k + bf
    phi = Jf / D ** (1 / k)
    Dp = j**k + b
    diffs = []
    for (ta, tb), (jab, bab, ba, bb) in (((t1, t1), (j11, b11, b1, b1)),
                                         ((t1, t2), (j12, b12, b1, b2)),
                                         ((t2, t2), (j22, b22, b2, b2))):
        lhs = _critical(_plain(sp.diff(phi, ta, tb)))
        rhs = (k * b * jab + (1 - 1 / k) * (j / b) * ba * bb - j * bab) / (k * Dp ** (1 + 1 / k))
        diffs.append(lhs - rhs)
    return _decide(diffs, "eq 38", NOTES["eq 38"].split(" The numeric")[0]
                   + " Decided for abstract C2 J, beta' > 0 at any critical point.")


def eq40() -> IdentityCheck:
    # first equality: kappa b |grad J|^2 = J grad b . grad J at a critical point
    d1 = _critical(k * b * (j1**2 + j2**2) - j * (b1 * j1 + b2 * j2))
    # second: grad beta' = beta'_ij grad bar-beta + bar-beta grad beta'_ij (product rule)
    bij = sp.Function("beta_ij", positive=True)(t1, t2)
    bbar = sp.Function("betabar", positive=True)(t1, t2)
    d2 = [sp.diff(bij * bbar, t) - (bij * sp.diff(bbar, t) + bbar * sp.diff(bij, t))
          for t in (t1, t2)]
    return _decide([d1, *d2], "eq 40", NOTES["eq 40"] + " Decided for abstract C2 functions.")


def eq31(n_robots=2, n_obstacles=1) -> IdentityCheck:
    m = build_model(ModelSpec.symbolic(n_robots, n_obstacles))
    N, B = m.N, m.spec.boundary_index
    diffs = []
    for (i, jj), grad in m.grad_beta_terms.items():
        want = [sp.Integer(0)] * m.dim
        qi, cj = m.robot(i), m.centre(jj)
        if jj == B:
            want[2 * i], want[2 * i + 1] = -2 * qi[0], -2 * qi[1]
        else:
            want[2 * i], want[2 * i + 1] = 2 * (qi[0] - cj[0]), 2 * (qi[1] - cj[1])
            if jj < N:
                want[2 * jj], want[2 * jj + 1] = -want[2 * i], -want[2 * i + 1]
        diffs += [sp.expand(g - w) for g, w in zip(grad, want, strict=True)]
    note = NOTES["eq 31"] + f" Decided on ModelSpec.symbolic({n_robots}, {n_obstacles})."
    return _decide(diffs, "eq 31", note)


def eq34(n_robots=2, n_obstacles=1) -> IdentityCheck:
    m = build_model(ModelSpec.symbolic(n_robots, n_obstacles))
    beta = sp.Mul(*m.beta_terms.values())
    diffs = [sp.cancel(sp.together(sp.diff(beta, v) / beta - g))
             for v, g in zip(m.q, m.grad_beta_over_beta, strict=True)]
    note = NOTES["eq 34"] + f" Decided on ModelSpec.symbolic({n_robots}, {n_obstacles})."
    return _decide(diffs, "eq 34", note)


def all_checks() -> tuple:
    """Every symbolic check, in equation order."""
    return (eq15(), eq28(), eq29(), eq30(), eq31(), eq34(), eq38(), eq40(), eq47())
