"""The checker's re-check of an exact critical point of J (``exact_witness``).

The record names a member of the collinear family of
:mod:`canav_verify.certificates.collinear_family` (written again here; two robots on a ray from
the target at ``r_s -+ s/2``, the others on the sweet-spot ring); the checker verifies the sign change of
``f(s) = s - 3 nu (d - s)^2`` exactly, and, with its own arb interval code, that the family's
hull is certainly in the region and every other robot pair certainly farther apart than
``d_kl``.
"""

from __future__ import annotations

import math
from fractions import Fraction

import sympy as sp

from canav_verify.checker.arb_code import arb_code
from canav_verify.checker.arb_endpoints import ArbInterval

__all__ = ["verify_exact_witness"]


def _ray(t: Fraction) -> tuple[Fraction, Fraction]:
    """The rational unit vector ((1 - t^2), 2t) / (1 + t^2)."""
    return (1 - t * t) / (1 + t * t), 2 * t / (1 + t * t)


def _sign_change(nu: Fraction, d: Fraction, s_lo: float, s_hi: float) -> bool:
    """f(s_lo) < 0 < f(s_hi) exactly, f(s) = s - 3 nu (d - s)^2."""
    def f(s):
        return Fraction(s) - 3 * nu * (d - Fraction(s)) ** 2
    return f(s_lo) < 0 < f(s_hi)


def _hull(model, x, i, j, t, others, s_lo, s_hi) -> list[tuple[float, float]]:
    """Per coordinate of (q, x), float bounds (one ulp out) of the family over [s_lo, s_hi]:
    robots i, j at r_s -+ s/2 along the ray of t from x, the others at r_s along theirs."""
    r_s = Fraction(int(model.spec.r_s.p), int(model.spec.r_s.q))
    points = {k: [(r_s, _ray(tk))] for k, tk in others.items()}
    e = _ray(t)
    points[i] = [(r_s - Fraction(s) / 2, e) for s in (s_lo, s_hi)]
    points[j] = [(r_s + Fraction(s) / 2, e) for s in (s_lo, s_hi)]
    out = []
    for k in range(model.N):
        for c in range(2):
            vals = [x[c] + r * u[c] for r, u in points[k]]
            out.append((math.nextafter(float(min(vals)), -math.inf),
                        math.nextafter(float(max(vals)), math.inf)))
    return out + [(float(x[0]), float(x[0])), (float(x[1]), float(x[1]))]


def _isolated(model, box, i, j) -> bool:
    conds = []
    for k, l in model.robot_pairs:
        if {k, l} != {i, j}:
            a, b = model.robot(k), model.robot(l)
            conds.append((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 > model.spec.d[(k, l)] ** 2)
    if not conds:
        return True
    return bool(arb_code(list(model.q), [sp.And(*conds)]).interval(*box[:2 * model.N])[0].yes)


def verify_exact_witness(prepared, region, record: dict) -> tuple[bool, str]:
    """``(ok, message)`` for a recorded exact critical point in ``region`` (a CheckRegion)."""
    model = prepared.model
    try:
        i, j = (int(v) for v in record["pair"])
        d = Fraction(int(model.spec.d[(i, j)].p), int(model.spec.d[(i, j)].q))
        nu = Fraction(int(model.spec.nu.p), int(model.spec.nu.q))
        s_lo, s_hi = (float(v) for v in record["s"])
        x = tuple(Fraction(v) for v in record["x"])
        others = {int(k): Fraction(v) for k, v in record["others"].items()}
        t = Fraction(record["t_pair"])
    except (KeyError, TypeError, ValueError) as exc:
        return False, f"malformed exact witness: {exc}"
    if set(others) != set(range(model.N)) - {i, j}:
        return False, "the exact witness does not place every robot"
    reg = prepared.workspace.target.region
    c = prepared.to_centred(reg.center)
    if x != (Fraction(float(c[0])), Fraction(float(c[1]))):
        return False, "the exact witness's target is not the target region's centre"
    if not _sign_change(nu, d, s_lo, s_hi):
        return False, "f(s) = s - 3 nu (d - s)^2 does not change sign on the recorded interval"
    box = [ArbInterval.from_floats(a, b) for a, b in _hull(model, x, i, j, t, others, s_lo, s_hi)]
    if not arb_code(list(region.symbols), [region.constraint]).interval(*box)[0].yes:
        return False, "the family is not certainly inside the region"
    if not _isolated(model, box, i, j):
        return False, "another robot pair is not certainly farther apart than d_kl"
    return True, "exact critical point of J in the region (sign change of f, arb intervals)"
