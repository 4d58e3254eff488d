"""The checker's re-proof that the scheduled and paper laws need an unbounded gain on F3
(``moving_target.law_ray``, issue 16).

The record (the argument is in :mod:`canav_verify.certificates.conditions.law_ray`) names a
point ``p*``: two robots on the sensing ring around ``x``, exactly ``d_ij`` apart
(``q_i, q_j = x + h e1 -+ (d/2) e2``, ``h = sqrt(r_s^2 - d^2/4)``, ``e1`` a rational unit vector),
and a direction ``v`` (``v_i, v_j = e1 +- sigma e2``). The checker, with its own code:

* checks the record's exact parts: ``e1`` a unit vector, ``sigma > 0``, ``0 < t0 < d/(2
  sigma)`` (so the pair is ``d - 2 sigma t`` apart, in ``(0, d)``), ``x`` in the target disc,
  ``h_lo^2 <= r_s^2 - d^2/4 <= h_hi^2``;
* proves ``J = 0``, ``(grad_x J)^T Phi x = 0`` and ``grad_q J = 0`` at ``p*`` exactly (SymPy on
  the model's expressions, ``h`` as the surd);
* rebuilds the box hull ``H`` of ``p*`` and ``p* + t0 v`` and re-derives in arb: every
  ``beta'_ij >= epsilon`` on ``H``, ``inf_H D_v N > 0``, some ``D_v D_m`` certainly non-zero and
  ``c_lower <= inf_H D_v N (inf_H beta')^(1/kappa) / sum_m sup_H |D_v D_m|^2`` (``D = grad_q J -
  (J/kappa) grad beta'/beta'``, derivatives by SymPy).

It imports no engine code.
"""

from __future__ import annotations

import math
from fractions import Fraction

import sympy as sp
from flint import arb, ctx

from canav_verify.certificates.conditions.moving_target import _numerator
from canav_verify.certificates.conditions.noise_goal import is_noise
from canav_verify.checker.arb_code import arb_code
from canav_verify.checker.arb_endpoints import ArbInterval
from canav_verify.checker.unbounded_replay import _outward
from canav_verify.symbolic.spec import exact

__all__ = ["recheck_law_ray"]


def _parse(record):
    x = tuple(Fraction(float.fromhex(a)) for a in record["x"])
    e1 = tuple(Fraction(a) for a in record["e1"])
    h = tuple(float.fromhex(a) for a in record["h"])
    return (x, e1, Fraction(record["sigma"]), h, float.fromhex(record["t0"]),
            float(record["c_lower"]), [int(k) for k in record["pair"]], list(record["laws"]))


def _in_disc(prepared, x) -> bool:
    reg = prepared.workspace.target.region
    d = [x[k] + Fraction(float(prepared.center[k])) - Fraction(float(reg.center[k]))
         for k in range(2)]
    return d[0] ** 2 + d[1] ** 2 <= Fraction(float(reg.radius)) ** 2


def _exact_zeros(prepared, x, e1, h2) -> bool:
    """``J``, ``N`` and ``grad_q J`` vanish at ``p*`` (SymPy, exact)."""
    m = prepared.model
    d = m.spec.d[(0, 1)]
    h = sp.sqrt(sp.Rational(h2.numerator, h2.denominator))
    e = [sp.Rational(a.numerator, a.denominator) for a in e1]
    e2 = (-e[1], e[0])
    xs = [sp.Rational(a.numerator, a.denominator) for a in x]
    pos = [xs[k] + h * e[k] + sign * d / 2 * e2[k] for sign in (-1, 1) for k in range(2)]
    subs = dict(zip(m.q, pos, strict=True))
    subs.update(dict(zip(m.x, xs, strict=True)))
    exprs = [m.J, _numerator(prepared), *m.grad_q_J_engine]
    return all(sp.simplify(f.xreplace(subs)) == 0 for f in exprs)


def _hull(x, e1, sigma, h, d, t0):
    e2 = (-e1[1], e1[0])
    v = [e1[0] + sigma * e2[0], e1[1] + sigma * e2[1], e1[0] - sigma * e2[0],
         e1[1] - sigma * e2[1]]
    box = []
    for k, (c, sign) in enumerate(((0, -1), (1, -1), (0, 1), (1, 1))):
        base = x[c] + sign * d / 2 * e2[c]
        a, b = sorted((Fraction(h[0]) * e1[c], Fraction(h[1]) * e1[c]))
        step = Fraction(t0) * v[k]
        box.append(_outward(base + a + min(step, Fraction(0)), base + b + max(step, Fraction(0))))
    return box + [(float(x[0]),) * 2, (float(x[1]),) * 2], v


def _along(v, parts):
    """``(lower, upper)`` balls of ``sum_k v_k I_k`` over intervals ``I_k``."""
    lo, hi = arb(0), arb(0)
    for vk, g in zip(v, parts, strict=True):
        a = arb(vk.numerator) / vk.denominator
        lo += a * (g.lo if vk >= 0 else g.hi)
        hi += a * (g.hi if vk >= 0 else g.lo)
    return lo, hi


def recheck_law_ray(prepared, record, *, epsilon) -> str:
    """``''`` when the recorded ray re-proves (see the module), else why not.

    Parameters
    ----------
    prepared : Prepared
    record : dict
        ``moving_target.law_ray``.
    epsilon : float
        F3's epsilon.
    """
    m = prepared.model
    if m.N != 2 or is_noise(prepared):
        return "a law ray needs two robots and eq 14's J"
    try:
        x, e1, sigma, h, t0, c, pair, laws = _parse(record)
    except (KeyError, TypeError, ValueError, AttributeError, ZeroDivisionError) as exc:
        return f"malformed law ray: {exc}"
    if pair != [0, 1] or not laws or not set(laws) <= {"scheduled", "paper"}:
        return f"the law ray's pair {pair} or laws {laws} are not what it proves"
    d, r_s = Fraction(str(m.spec.d[(0, 1)])), Fraction(str(m.spec.r_s))
    h2 = r_s * r_s - d * d / 4
    if e1[0] ** 2 + e1[1] ** 2 != 1 or not sigma > 0 or not h2 > 0:
        return "e1 must be a unit vector, sigma > 0 and d_ij < 2 r_s"
    if not (math.isfinite(t0) and 0 < t0 and Fraction(t0) < d / (2 * sigma)
            and math.isfinite(c) and c > 0):
        return "the law ray needs 0 < t0 < d/(2 sigma) and a finite c_lower > 0"
    if not _in_disc(prepared, x):
        return "the law ray's target point is not in the target disc"
    if not (0 <= h[0] and Fraction(h[0]) ** 2 <= h2 <= Fraction(h[1]) ** 2):
        return "the law ray's h bracket does not contain sqrt(r_s^2 - d^2/4)"
    if not _exact_zeros(prepared, x, e1, h2):
        return "J, (grad_x J)^T Phi x or grad_q J does not vanish at the ray's origin"
    box, v = _hull(x, e1, sigma, h, d, t0)
    H = [ArbInterval.from_floats(a, b) for a, b in box]
    kappa = sp.Rational(repr(float(prepared.workspace.navigation.kappa)))
    D = [g - m.J / kappa * b for g, b in zip(m.grad_q_J_engine, m.grad_beta_over_beta,
                                             strict=True)]
    q, N = list(m.q), _numerator(prepared)
    n = len(q)
    exprs = [m.beta, *m.beta_terms.values(), *(sp.diff(N, s) for s in q),
             *(sp.diff(f, s) for f in D for s in q)]
    old, ctx.prec = ctx.prec, 128
    try:
        return _enclosed(prepared, exprs, H, v, n, c, epsilon, kappa)
    finally:
        ctx.prec = old


def _enclosed(prepared, exprs, H, v, n, c, epsilon, kappa) -> str:
    """The arb part of :func:`recheck_law_ray` on the hull ``H``."""
    m = prepared.model
    out = arb_code([*m.q, *m.x], exprs).interval(*H)
    if any(g.whole or not (g.lo.is_finite() and g.hi.is_finite()) for g in out):
        return "an enclosure on the law ray's hull is unbounded"
    B, betas, rest = out[0], out[1:1 + len(m.beta_terms)], out[1 + len(m.beta_terms):]
    eps = exact(epsilon, "epsilon")  # the decimal's rational, not its double
    if not (B.lo > 0 and all(b.lo >= arb(int(eps.p)) / int(eps.q) for b in betas)):
        return "the law ray's hull is not certainly in F3 (some beta'_ij < epsilon)"
    dN = _along(v, rest[:n])[0]
    dD = [_along(v, rest[n * (1 + r):n * (2 + r)]) for r in range(n)]
    if not dN > 0:
        return "D_v (grad_x J)^T Phi x is not certainly positive on the law ray's hull"
    if not any(a > 0 or b < 0 for a, b in dD):
        return "no component of D_v D is certainly non-zero on the law ray's hull"
    den = arb(0)
    for a, b in dD:
        top = abs(a).union(abs(b)).upper()  # sup_H |D_v D_m|
        den += top * top
    root = (B.lo ** (arb(kappa.q) / arb(kappa.p))).lower()  # (inf_H beta')^(1/kappa)
    bound = ((dN.lower() * root).lower() / den.upper()).lower()
    if not bool(arb(c) <= bound):
        return f"c_lower {c!r} is not below the re-derived {bound}"
    return ""
