"""An exact critical point of J in F3 for N >= 2: Lemma 4's T is infinite.

Put robots ``i`` and ``j`` on one ray from the target ``x`` (unit direction ``e``), at distances
``r_s - s/2`` and ``r_s + s/2``, so that their distance is ``s``, and every other robot on the
sweet-spot ring ``||q_k - x|| = r_s``, farther than ``d_kl`` from every robot. Then (eqs 14-16)

    grad_{q_i} J = 2 (n_i - r_s) e_i + g'(s) (q_i - q_j)/s = (3 nu (d_ij - s)^2 - s) e,
    grad_{q_j} J = -(3 nu (d_ij - s)^2 - s) e,      grad_{q_k} J = 0  (k != i, j),

so ``grad J = 0`` exactly when ``f(s) = s - 3 nu (d_ij - s)^2 = 0``. ``f`` is continuous, with
``f(0) < 0 < f(d_ij)``, so such an ``s`` exists in ``(0, d_ij)`` for every ``nu``: at that
configuration ``J = s^2/2 + nu (d_ij - s)^3 > 0`` and the pair is closer than ``d_ij``, so the
point is outside ``F_d(delta)``. When the whole family for ``s`` in a tiny interval
``[s_lo, s_hi]`` with ``f(s_lo) < 0 < f(s_hi)`` lies certainly in F3 (interval arithmetic on the
hull of the family), F3 contains a point where ``grad J = 0``: ``inf ||grad J|| = 0`` over F3
and the ratio of eq 32 is unbounded, so ``kappa > T(delta, epsilon)`` cannot be met by any kappa.
(This refutes Lemma 4's sufficient condition; it does not show that phi has a critical point.)

Every coordinate is an exact rational (rational unit vectors ``((1 - t^2), 2t) / (1 + t^2)``) except
``s``; :func:`verify_collinear` re-checks a recorded witness with arb end-point intervals.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import sympy as sp

from canav_verify.intervals.arb_interval import ArbInterval
from canav_verify.intervals.arb_printer import arb_truth_lambdify
from canav_verify.intervals.arith import Interval
from canav_verify.intervals.printer import truth_lambdify

__all__ = ["find_collinear_critical_point", "verify_collinear"]


def _unit(t: Fraction) -> tuple[Fraction, Fraction]:
    d = 1 + t * t
    return ((1 - t * t) / d, 2 * t / d)


def _root_bracket(nu: Fraction, d: Fraction) -> tuple[float, float]:
    """A tiny float interval around the root of s = 3 nu (d - s)^2 in (0, d)."""
    a, b, c = 3 * float(nu), -(6 * float(nu) * float(d) + 1), 3 * float(nu) * float(d) ** 2
    s = (-b - math.sqrt(b * b - 4 * a * c)) / (2 * a)
    return (s * (1 - 1e-9), s * (1 + 1e-9))


def _f_sign_ok(nu: Fraction, d: Fraction, s_lo: float, s_hi: float) -> bool:
    """Exact rational check f(s_lo) < 0 < f(s_hi), f(s) = s - 3 nu (d - s)^2."""
    def f(s):
        s = Fraction(s)
        return s - 3 * nu * (d - s) ** 2
    return f(s_lo) < 0 < f(s_hi)


def _family(model, x, i, j, t_pair, others, s_lo, s_hi):
    """Box hull (lo, hi) over (q, x) of the family for s in [s_lo, s_hi], exact ends widened."""
    r_s = Fraction(int(model.spec.r_s.p), int(model.spec.r_s.q))
    e = _unit(t_pair)
    N = model.N
    lo, hi = np.zeros(2 * N + 2), np.zeros(2 * N + 2)

    def put(k, pts):
        for c in range(2):
            vals = [p[c] for p in pts]
            lo[2 * k + c] = math.nextafter(float(min(vals)), -math.inf)
            hi[2 * k + c] = math.nextafter(float(max(vals)), math.inf)

    S = (Fraction(s_lo), Fraction(s_hi))
    put(i, [(x[0] + (r_s - s / 2) * e[0], x[1] + (r_s - s / 2) * e[1]) for s in S])
    put(j, [(x[0] + (r_s + s / 2) * e[0], x[1] + (r_s + s / 2) * e[1]) for s in S])
    for k, t in others.items():
        u = _unit(t)
        put(k, [(x[0] + r_s * u[0], x[1] + r_s * u[1])])
    lo[2 * N], hi[2 * N] = float(x[0]), float(x[0])
    lo[2 * N + 1], hi[2 * N + 1] = float(x[1]), float(x[1])
    return lo, hi


def _isolated(model, lo, hi, i, j, *, arithmetic: str = "float") -> bool:
    """Every robot pair other than (i, j) is certainly farther apart than d_kl on the box
    (``arithmetic``: the engine's float intervals, or the checker's arb end-point intervals)."""
    conds = []
    for k, l in model.robot_pairs:
        if {k, l} == {i, j}:
            continue
        a, b = model.robot(k), model.robot(l)
        conds.append((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 > model.spec.d[(k, l)] ** 2)
    if not conds:
        return True
    if arithmetic == "arb":
        T = arb_truth_lambdify(list(model.q), [sp.And(*conds)], arithmetic="interval")
        return bool(T(*[ArbInterval.from_floats(lo[c], hi[c]) for c in range(2 * model.N)])[0].yes)
    T = truth_lambdify(list(model.q), [sp.And(*conds)])
    box = [Interval(lo[c], hi[c]) for c in range(2 * model.N)]
    return bool(np.all(T(*box)[0].yes))


def find_collinear_critical_point(prepared, region) -> dict | None:
    """Search the family of the module docstring for a member certainly in ``region`` (F3).

    Returns the record of the witness (JSON types; coordinates in the model frame as exact
    rationals written ``"p/q"``, ``s`` as its float interval), or None.
    """
    model = prepared.model
    if model.N < 2:
        return None
    nu = Fraction(int(model.spec.nu.p), int(model.spec.nu.q))
    reg = prepared.workspace.target.region
    c = prepared.to_centred(reg.center)
    x = (Fraction(float(c[0])), Fraction(float(c[1])))
    ts = [Fraction(k, 4) for k in range(-12, 13)] + [Fraction(4 * k + 1, 1) for k in range(4)]
    for i, j in model.robot_pairs:
        d = Fraction(int(model.spec.d[(i, j)].p), int(model.spec.d[(i, j)].q))
        s_lo, s_hi = _root_bracket(nu, d)
        if not _f_sign_ok(nu, d, s_lo, s_hi):
            continue
        rest = [k for k in range(model.N) if k not in (i, j)]
        for t in ts:
            for shift in range(len(ts)):
                others = {k: ts[(ts.index(t) + shift + 5 * (n + 1)) % len(ts)]
                          for n, k in enumerate(rest)}
                lo, hi = _family(model, x, i, j, t, others, s_lo, s_hi)
                inside, _ = region.classify(lo[None, :], hi[None, :])
                if bool(inside[0]) and _isolated(model, lo, hi, i, j):
                    return {
                        "family": "collinear pair on a ray from the target",
                        "pair": [i, j], "t_pair": str(t),
                        "others": {str(k): str(v) for k, v in others.items()},
                        "x": [str(x[0]), str(x[1])], "s": [s_lo, s_hi],
                        "point": {n: float((a + b) / 2) for n, a, b in
                                  zip(region.names, lo, hi, strict=True)},
                    }
                if not rest:
                    break
    return None


def verify_collinear(prepared, region, record: dict) -> tuple[bool, str]:
    """Re-check a recorded witness: exact sign change of f, and the family's hull certainly in
    the region (arb end-point intervals) with every other pair isolated."""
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
    if not _f_sign_ok(nu, d, s_lo, s_hi):
        return False, "f(s) = s - 3 nu (d - s)^2 does not change sign on the recorded interval"
    lo, hi = _family(model, x, i, j, t, others, s_lo, s_hi)
    T = arb_truth_lambdify(list(region.symbols), [region.constraint], arithmetic="interval")
    box = [ArbInterval.from_floats(a, b) for a, b in zip(lo, hi, strict=True)]
    if not T(*box)[0].yes:
        return False, "the family is not certainly inside the region"
    if not _isolated(model, lo, hi, i, j, arithmetic="arb"):
        return False, "another robot pair is not certainly farther apart than d_kl"
    return True, "exact critical point of J in the region (sign change of f, arb intervals)"
