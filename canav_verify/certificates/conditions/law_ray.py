"""The scheduled and paper laws' required gain is unbounded on F3 for a team, proved along a ray
(issue 16, "rays").

For a law ``u = -mu c grad_q psi`` psi decreases at a point of F3 iff ``mu > R / c``
(:mod:`.moving_target`), with ``R = J N / D2``, ``N = (grad_x J)^T Phi x``, ``D = grad_q J -
(J/kappa) grad beta'/beta'`` and ``D2 = ||D||^2``. For the scheduled law ``c = phi = J / (J^kappa
+ beta')^(1/kappa)``, so J cancels::

    R / phi = N (J^kappa + beta')^(1/kappa) / D2 >= N beta'^(1/kappa) / D2,

and the paper's law divides this by ``1 - w = beta' / (J^kappa + beta') <= 1``: its ratio is at
least as large.

Two robots ``i, j`` on the sensing ring around ``x``, exactly ``d = d_ij`` apart (eq 14-15)::

    q_i = x + h e1 - (d/2) e2,   q_j = x + h e1 + (d/2) e2,   h = sqrt(r_s^2 - d^2/4),

``(e1, e2)`` a rotation with rational entries. At this point ``p*`` every sensing term ``(n_k -
r_s)^2`` and the pair term ``nu Max(0, d - r)^3`` vanish with their first derivatives, so ``J =
0``, ``grad_q J = 0``, ``grad_x J = 0`` (``N = 0``) and ``D = 0`` (``beta' > 0``); ``p*`` lies in
F_d (eq 22), not in F3. Along ``p(t) = p* + t v`` with ``v_i = e1 + sigma e2``, ``v_j = e1 - sigma
e2`` the pair is ``r(t) = d - 2 sigma t < d`` apart (not in F_d, and ``J >= nu (2 sigma t)^3 >
0``), and the mean-value theorem on the box hull ``H`` of ``p*`` and ``p(t0)`` gives::

    N(p(t)) = t D_v N(xi),   D_m(p(t)) = t D_v D_m(xi_m)    (xi, xi_m in H),

so for every ``t`` in ``(0, t0]``::

    t R / phi >= inf_H D_v N (inf_H beta')^(1/kappa) / sum_m sup_H |D_v D_m|^2 = c.

If every ``beta'_ij >= epsilon`` on ``H`` (with ``r(t) < d``: ``p(t)`` in F3 by the reduced form
of :func:`~canav_verify.certificates.paper_regions.cond_F3`), ``x`` is in the target disc,
``inf_H D_v N > 0`` and some ``D_v D_m`` is certainly non-zero on ``H``, then ``R / c >= c_lower /
t``: no finite gain makes psi decrease on F3 for either law (``log10 mu_min = +inf``, exponent 1;
measured at 50 digits on ref-two-robots-one-obstacle, ``t R/phi -> 0.2815``). The psi law is not
concerned: there ``R ~ t -> 0``.

The enclosures here are the engine's interval evaluators (the partial derivatives, combined
with ``v`` exactly in rationals); the checker re-proves the record in arb, and checks ``J, N,
grad_q J = 0`` at ``p*`` exactly with SymPy (:mod:`canav_verify.checker.law_ray_replay`).
"""

from __future__ import annotations

import math
from fractions import Fraction

import mpmath
import numpy as np
import sympy as sp

from canav_verify.bounds import _compile
from canav_verify.certificates.conditions.moving_target import _numerator, static
from canav_verify.certificates.conditions.noise_goal import is_noise
from canav_verify.symbolic.spec import exact

__all__ = ["LAWS", "RAY_T0", "ROTATIONS", "SIGMA", "law_ray_exprs", "law_ray_hull", "prove_law_ray"]

LAWS = ("scheduled", "paper")
"""The laws whose required gain the ray shows unbounded."""
SIGMA = Fraction(1, 4)
"""The squeeze ``sigma`` of the ray's direction (the pair closes at ``2 sigma`` per unit t)."""
RAY_T0 = (1e-4, 1e-6)
"""Ray lengths ``t0`` tried, longest first."""
ROTATIONS = tuple(dict.fromkeys(
    (Fraction(sa * a, c), Fraction(sb * b, c))
    for a, b, c in ((1, 0, 1), (0, 1, 1), (3, 4, 5), (4, 3, 5), (5, 12, 13), (12, 5, 13))
    for sa in (1, -1) for sb in (1, -1)))
"""Rational unit vectors ``e1 = (cos, sin)`` tried (``e2`` is ``e1`` turned by 90 degrees)."""


def law_ray_exprs(prepared) -> list:
    """``[beta', beta'_ij..., dN/dq_k..., dD_m/dq_k...]`` (SymPy, over ``q`` then ``x``;
    ``2N`` partials of N, then ``(2N)^2`` of D row by row)."""
    m = prepared.model
    kappa = sp.Rational(repr(float(prepared.workspace.navigation.kappa)))
    N = _numerator(prepared)
    D = [g - m.J / kappa * b for g, b in zip(m.grad_q_J_engine, m.grad_beta_over_beta,
                                             strict=True)]
    q = list(m.q)
    return [m.beta, *m.beta_terms.values(), *(sp.diff(N, s) for s in q),
            *(sp.diff(dm, s) for dm in D for s in q)]


def _outward(lo: Fraction, hi: Fraction) -> tuple[float, float]:
    a, b = float(lo), float(hi)
    a = a if Fraction(a) <= lo else math.nextafter(a, -math.inf)
    b = b if Fraction(b) >= hi else math.nextafter(b, math.inf)
    return a, b


def _h_bracket(r_s: Fraction, d: Fraction) -> tuple[float, float]:
    """Floats ``h_lo <= sqrt(r_s^2 - d^2/4) <= h_hi`` (checked exactly)."""
    h2 = r_s * r_s - d * d / 4
    h = math.sqrt(float(h2))
    lo, hi = math.nextafter(h, 0.0), math.nextafter(h, math.inf)
    while Fraction(lo) ** 2 > h2:
        lo = math.nextafter(lo, 0.0)
    while Fraction(hi) ** 2 < h2:
        hi = math.nextafter(hi, math.inf)
    return lo, hi


def law_ray_hull(x, e1, h, d, t0, sigma) -> tuple[list[float], list[float], list[Fraction]]:
    """The box hull of ``p*`` (``h`` in ``[h_lo, h_hi]``) and ``p* + t0 v`` over ``(q_i, q_j,
    x)``, rounded outward, and ``v`` (exact). Two robots, ``x`` and ``e1`` exact rationals."""
    e2 = (-e1[1], e1[0])
    v = [e1[0] + sigma * e2[0], e1[1] + sigma * e2[1], e1[0] - sigma * e2[0],
         e1[1] - sigma * e2[1]]
    lo, hi = [], []
    for k, sign in ((0, -1), (1, -1), (0, 1), (1, 1)):
        base = x[k] + sign * d / 2 * e2[k]
        a, b = sorted((Fraction(h[0]) * e1[k], Fraction(h[1]) * e1[k]))
        step = Fraction(t0) * v[len(lo)]
        f = _outward(base + a + min(step, Fraction(0)), base + b + max(step, Fraction(0)))
        lo.append(f[0])
        hi.append(f[1])
    return lo + [float(x[0]), float(x[1])], hi + [float(x[0]), float(x[1])], v


def _evaluator(prepared):
    m = prepared.model
    return _compile.interval_evaluator([*m.q, *m.x], law_ray_exprs(prepared))


def _dot(v, lo, hi) -> tuple[Fraction, Fraction]:
    """``sum_k v_k [lo_k, hi_k]`` exactly."""
    a = sum((min(vk * Fraction(l_), vk * Fraction(h_)) for vk, l_, h_ in zip(v, lo, hi,
                                                                           strict=True)),
            Fraction(0))
    b = sum((max(vk * Fraction(l_), vk * Fraction(h_)) for vk, l_, h_ in zip(v, lo, hi,
                                                                           strict=True)),
            Fraction(0))
    return a, b


def _bound(prepared, LO, HI, v, epsilon) -> float | None:
    """``c_lower`` from the enclosures on ``H`` (module docstring), or None."""
    n = 2 * prepared.model.N
    n_beta = len(prepared.model.beta_terms)
    vals = np.concatenate([LO, HI])
    if not np.all(np.isfinite(vals)):
        return None
    b_lo = LO[0]
    eps = exact(epsilon, "epsilon")  # the decimal's rational, not its double
    if not (b_lo > 0 and all(Fraction(float(LO[1 + k])) >= Fraction(int(eps.p), int(eps.q))
                             for k in range(n_beta))):
        return None
    off = 1 + n_beta
    dN = _dot(v, LO[off:off + n], HI[off:off + n])
    dD = [_dot(v, LO[off + n * (1 + r):off + n * (2 + r)], HI[off + n * (1 + r):off + n * (2 + r)])
          for r in range(n)]
    if not (dN[0] > 0 and any(a > 0 or b < 0 for a, b in dD)):
        return None
    den = sum(max(abs(a), abs(b)) ** 2 for a, b in dD)
    kappa = float(prepared.workspace.navigation.kappa)
    with mpmath.workprec(113):
        iv = mpmath.iv
        root = iv.exp(iv.log(iv.mpf(float(b_lo))) / iv.mpf(kappa))  # beta_lo^(1/kappa)
        c = iv.mpf(dN[0].numerator) / dN[0].denominator * root / (
            iv.mpf(den.numerator) / den.denominator)
        a = mpmath.mpf(c.a) * (1 - mpmath.mpf(2) ** -20)  # a margin for the checker's own enclosures
        f = float(mpmath.mpf(a))
        f = math.nextafter(f, 0.0) if mpmath.mpf(f) > a else f
    return f if f > 0 and math.isfinite(f) else None


def _x_candidates(prepared) -> list[tuple[Fraction, Fraction]]:
    """The target disc's centre and four points half-way to its edge (model frame, floats)."""
    reg = prepared.workspace.target.region
    c = [Fraction(float(reg.center[k])) - Fraction(float(prepared.center[k])) for k in range(2)]
    r = Fraction(float(reg.radius)) / 2
    out = []
    for dx, dy in ((0, 0), (1, 0), (-1, 0), (0, 1), (0, -1)):
        p = (Fraction(float(c[0] + dx * r)), Fraction(float(c[1] + dy * r)))
        if (p[0] - c[0]) ** 2 + (p[1] - c[1]) ** 2 <= Fraction(float(reg.radius)) ** 2:
            out.append(p)
    return out


def prove_law_ray(prepared, *, epsilon) -> dict | None:
    """The ray record (module docstring), or None.

    Parameters
    ----------
    prepared : Prepared
        Two robots, eq 14's J (not eq 51), a moving target.
    epsilon : float or sympy.Rational
        F3's epsilon.

    Returns
    -------
    dict or None
        ``pair``, ``x`` (model frame, hex), ``e1`` and ``sigma`` (fraction strings), ``h``
        (hex bracket), ``t0`` (hex), ``c_lower`` (``t R/c >= c_lower`` on ``(0, t0]`` for the
        laws in ``laws``), ``exponent`` (1) and a ``statement``.
    """
    m = prepared.model
    if m.N != 2 or static(prepared.workspace) or is_noise(prepared):
        return None
    d, r_s = Fraction(str(m.spec.d[(0, 1)])), Fraction(str(m.spec.r_s))
    if not (0 < d < 2 * r_s) or not float(m.spec.nu) > 0:
        return None
    h = _h_bracket(r_s, d)
    E = _evaluator(prepared)
    best = None
    for t0 in RAY_T0:
        for x in _x_candidates(prepared):
            for e1 in ROTATIONS:
                lo, hi, v = law_ray_hull(x, e1, h, d, t0, SIGMA)
                LO, HI = E(np.array([lo]), np.array([hi]))
                c = _bound(prepared, LO[0], HI[0], v, epsilon)
                if c is not None and (best is None or c > best[0]):
                    best = (c, x, e1)
        if best is not None:
            c, x, e1 = best
            return {"pair": [0, 1], "x": [float(a).hex() for a in x],
                    "e1": [str(a) for a in e1], "sigma": str(SIGMA),
                    "h": [a.hex() for a in h], "t0": float(t0).hex(), "c_lower": c,
                    "exponent": 1, "laws": list(LAWS),
                    "statement": "t R(p* + t v) / c(p* + t v) >= c_lower for every t in (0, t0] "
                                 "and the laws listed: p* has both robots on the sensing ring "
                                 "exactly d_ij apart (J, grad J, N = 0), p* + t v lies in F3 "
                                 "(the pair d_ij - 2 sigma t apart); no finite gain works"}
    return None
