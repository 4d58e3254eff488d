"""The checker's re-proof of ``sup R0 = +inf`` along a ray (``exact_witness.ray``, issue 16).

The certificate's ``sup_moving_target_R0`` may record the collinear critical point ``p*`` of J
(:mod:`.exact_witness`) with a ray ``(v, t0, c_lower)``; the claim (the argument is in
:mod:`canav_verify.certificates.conditions.unbounded_ratio`) is ``t R0(p* + t v) >= c_lower``
for every ``t`` in ``(0, t0]``. The checker re-derives it with its own arb interval code on the
box hull ``H`` of the family and of its shift by ``t0 v``: ``H`` certainly in F3, and
``c_lower <= inf_H J inf_H D_v N / sum_k sup_H |D_v G_k|^2`` with ``inf_H J > 0``,
``inf_H D_v N > 0`` and some ``D_v G_k`` certainly non-zero (``N = (grad_x J)^T Phi x``,
``G = grad_q J``, derivatives by SymPy on the model's expressions). It imports no engine code.
"""

from __future__ import annotations

import math
from fractions import Fraction

import sympy as sp
from flint import arb

from canav_verify.checker.arb_code import arb_code
from canav_verify.checker.arb_endpoints import ArbInterval
from canav_verify.checker.exact_witness import _hull, verify_exact_witness

__all__ = ["verify_ray"]


def _outward(lo: Fraction, hi: Fraction) -> tuple[float, float]:
    a, b = float(lo), float(hi)
    a = a if Fraction(a) <= lo else math.nextafter(a, -math.inf)
    b = b if Fraction(b) >= hi else math.nextafter(b, math.inf)
    return a, b


def verify_ray(prepared, region, record: dict, numerator, *, floor) -> tuple[bool, str]:
    """``(ok, message)`` for a recorded ray (see the module) over ``region`` (F3, a
    CheckRegion); ``numerator`` is ``(grad_x J)^T Phi x``, ``floor`` the bracket's floor of
    ``||grad_q J||`` (it must be absent or ``<= 0``)."""
    ok, msg = verify_exact_witness(prepared, region, record)
    if not ok:
        return False, msg
    if floor is not None and floor > 0:
        return False, f"a floor {floor!r} > 0 of ||grad_q J|| makes R0 bounded"
    m = prepared.model
    n = 2 * m.N
    try:
        ray = record["ray"]
        v = [float.fromhex(a) for a in ray["v"]]
        t0 = float.fromhex(ray["t0"])
        c = float(ray["c_lower"])
        i, j = (int(k) for k in record["pair"])
        x = tuple(Fraction(a) for a in record["x"])
        others = {int(k): Fraction(t) for k, t in record["others"].items()}
        t, (s_lo, s_hi) = Fraction(record["t_pair"]), (float(a) for a in record["s"])
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        return False, f"malformed ray: {exc}"
    if len(v) != n or not all(math.isfinite(a) for a in v) or not any(v):
        return False, f"the ray's direction must give {n} finite robot coordinates, not all 0"
    if not (math.isfinite(t0) and t0 > 0 and math.isfinite(c) and c > 0):
        return False, "the ray needs t0 > 0 and c_lower > 0, both finite"
    box = _hull(m, x, i, j, t, others, s_lo, s_hi)
    for k, vk in enumerate(v):
        step = Fraction(t0) * Fraction(vk)
        lo, hi = box[k]
        box[k] = _outward(Fraction(lo) + min(step, Fraction(0)),
                          Fraction(hi) + max(step, Fraction(0)))
    H = [ArbInterval.from_floats(a, b) for a, b in box]
    if not arb_code(list(region.symbols), [region.constraint]).interval(*H)[0].yes:
        return False, "the ray's hull is not certainly inside the region"
    q = list(m.q)
    vq = [sp.Rational(Fraction(a)) for a in v]
    exprs = [m.J, sp.Add(*(a * sp.diff(numerator, s) for a, s in zip(vq, q, strict=True)))]
    exprs += [sp.Add(*(a * sp.diff(g, s) for a, s in zip(vq, q, strict=True)))
              for g in m.grad_q_J_engine]
    J, dN, *dG = arb_code(list(region.symbols), exprs).interval(*H)
    ends = [e for g in (J, dN, *dG) for e in ((g.lo, g.hi) if not g.whole else (None,))]
    if any(e is None or not e.is_finite() for e in ends):
        return False, "an enclosure on the ray's hull is unbounded"
    if not (J.lo > 0 and dN.lo > 0):
        return False, "J or D_v N is not certainly positive on the ray's hull"
    if not any(g.lo > 0 or g.hi < 0 for g in dG):
        return False, "no component of D_v grad_q J is certainly non-zero on the ray's hull"
    den = arb(0)
    for g in dG:
        top = abs(g.lo) if abs(g.lo) > abs(g.hi) else abs(g.hi)
        den += top * top
    bound = J.lo * dN.lo / den
    if not bool(arb(c) <= bound):
        return False, f"c_lower {c!r} is not below the re-derived {bound}"
    return True, (f"sup R0 = +inf: t R0(p* + t v) >= {c:.4g} on (0, {t0:.3g}] re-proved in arb "
                  "(mean value on the ray's hull)")
