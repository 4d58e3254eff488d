"""The SymPy -> arb printer (the checker's arithmetic): enclosure of 50-digit values, agreement
with the interval printer (the two enclosures overlap and both contain the truth), constants,
precision, conditions, boxes."""

from __future__ import annotations

from fractions import Fraction

import mpmath
import numpy as np
import pytest
import sympy as sp
from flint import arb, ctx
from test_intervals_reference import (
    DPS,
    SYMBOLS,
    X,
    Y,
    Z,
    random_box_ends,
    random_condition,
    random_expression,
    random_point,
    reference,
    reference_truth,
)

from canav_verify.errors import ArgumentError
from canav_verify.intervals import (
    ArbTruth,
    Interval,
    arb_lambdify,
    arb_truth_lambdify,
    box_to_arb,
    interval_lambdify,
)
from canav_verify.symbolic.functions import UnitX, UnitY


def ends(ball: arb):
    """Exact ends of a ball as mpf (None for NaN; +-inf for an infinite radius)."""
    if ball.is_nan():
        return None
    if not ball.is_finite():
        return mpmath.mpf("-inf"), mpmath.mpf("inf")
    out = []
    for end in (ball.lower(), ball.upper()):
        man, exp = end.man_exp()
        out.append(mpmath.mpf((int(man), int(exp))))
    return tuple(out)


def ball_contains(ball: arb, value) -> bool:
    e = ends(ball)
    if e is None:
        return True  # NaN: unknown, the whole line
    with mpmath.workdps(DPS):
        tol = mpmath.mpf(10) ** (-DPS + 8) * max(1, abs(value))
        return e[0] <= value + tol and value - tol <= e[1]


def box_balls(rng, n, dim=3):
    pairs = [random_box_ends(rng, n) for _ in range(dim)]
    floats = [(lo, hi) for lo, hi in pairs]
    balls = [[box_to_arb(a, b) for a, b in zip(lo, hi, strict=True)] for lo, hi in floats]
    return floats, balls


def check(expr, args, rng, n=40, points=2):
    """arb encloses 50-digit point values; the interval enclosure overlaps it; returns #checks."""
    f_arb = arb_lambdify(args, [expr])
    f_iv = interval_lambdify(args, [expr])
    floats, balls = box_balls(rng, n, len(args))
    (iv,) = f_iv(*(Interval(lo, hi) for lo, hi in floats))
    checked = 0
    for k in range(n):
        (ball,) = f_arb(*(b[k] for b in balls))
        e = ends(ball)
        if e is not None:  # both contain the exact range over the box, so they overlap
            assert e[0] <= mpmath.mpf(float(iv.hi[k])) and mpmath.mpf(float(iv.lo[k])) <= e[1], (
                expr,
                k,
                ball,
                iv[k],
            )
        for _ in range(points):
            point = {
                s: float(random_point(rng, lo[k], hi[k]))
                for s, (lo, hi) in zip(args, floats, strict=True)
            }
            v = reference(expr, point)
            if v is None:
                continue
            checked += 1
            assert ball_contains(ball, v), (expr, point, ball, v)
    return checked


@pytest.mark.parametrize("seed", range(8))
def test_random_expressions_enclose_50_digit_values_and_overlap_intervals(seed):
    rng = np.random.default_rng(1000 + seed)
    checked = 0
    for _ in range(3):
        checked += check(random_expression(rng, 3), SYMBOLS, rng)
    assert checked > 60


def test_j_like_expression():
    q1x, q1y, q2x, q2y, xx, xy = syms = sp.symbols("q1x q1y q2x q2y xx xy", real=True)
    J = (sp.sqrt((q1x - xx) ** 2 + (q1y - xy) ** 2) - 5) ** 2 + 10 * sp.Max(
        0, 8 - sp.sqrt((q1x - q2x) ** 2 + (q1y - q2y) ** 2)
    ) ** 3
    rng = np.random.default_rng(7)
    assert check(J, syms, rng, n=60) > 100
    # a point box is enclosed to about the working precision, and agrees with the intervals
    pt = [1.5, -2.0, 3.25, 0.5, 0.0, 1.0]
    (ball,) = arb_lambdify(syms, [J])(*pt)
    (iv,) = interval_lambdify(syms, [J])(*pt)
    v = reference(J, dict(zip(syms, pt, strict=True)))
    assert ball_contains(ball, v) and float(ball.rad()) < 1e-11
    assert iv.lo <= float(ball.mid()) <= iv.hi


def test_piecewise_heaviside_and_unit_vectors():
    rng = np.random.default_rng(8)
    pw = sp.Piecewise((X**2, X < 0), (1 - X, sp.And(X >= 0, Y > 1)), (sp.Heaviside(Y - 2), True))
    assert check(pw, [X, Y], rng, n=80) > 100
    assert check(sp.Heaviside(X) + sp.Heaviside(Y, 1), [X, Y], rng, n=60) > 80
    for unit in (UnitX, UnitY):
        assert check(unit(X - Y, Z), SYMBOLS, rng, n=60) > 80
        (ball,) = arb_lambdify([X, Y], [unit(X, Y)])(box_to_arb(-1.0, 1.0), box_to_arb(0.0, 2.0))
        lo, hi = ends(ball)
        assert lo >= -1 - 1e-8 and hi <= 1 + 1e-8 and lo <= 0 <= hi  # arb radii: 30 bits
    (h,) = arb_lambdify([X], [sp.Heaviside(X)])(box_to_arb(-1.0, 1.0))
    lo, hi = ends(h)
    assert lo <= 0 and hi >= 1
    (one,) = arb_lambdify([X], [sp.Piecewise((X, X < 0), (5, True))])(box_to_arb(1.0, 2.0))
    assert one == 5


def exact_ends(ball: arb) -> tuple[Fraction, Fraction]:
    out = []
    for end in (ball.lower(), ball.upper()):
        man, exp = (int(v) for v in end.man_exp())
        out.append(Fraction(man) * Fraction(2) ** exp)
    return out[0], out[1]


def test_constants_are_exact_or_enclosed():
    f = arb_lambdify([X], [sp.Float(0.3) * X, sp.Rational(17, 10) * X, X + 10**20 + 1])
    a, b, c = f(1)
    for ball, exact in ((a, Fraction(3, 10)), (a, Fraction(0.3)), (b, Fraction(17, 10))):
        lo, hi = exact_ends(ball)
        assert lo <= exact <= hi and hi - lo < Fraction(1, 10**15)
    lo, hi = exact_ends(c)
    assert lo <= 10**20 + 1 <= hi  # the integer is exact; the sum rounds at 53 bits
    assert "_rat(17, 10)" in f.source and "_rat(3, 10)" in f.source


def test_precision_is_settable_and_restored():
    f = arb_lambdify([X], [sp.Rational(1, 3) * X + sp.sqrt(X)])
    old = ctx.prec
    (low,) = f(2)
    (high,) = f(2, prec=200)
    assert ctx.prec == old
    assert float(high.rad()) < 1e-50 < float(low.rad())
    assert low.overlaps(high)
    with pytest.raises(ArgumentError, match="prec"):
        f(2, prec=1)


@pytest.mark.parametrize("seed", range(3))
def test_random_conditions_never_decide_wrongly(seed):
    rng = np.random.default_rng(2000 + seed)
    decided = 0
    for _ in range(4):
        cond = random_condition(rng, 2)
        g = arb_truth_lambdify(SYMBOLS, [cond])
        floats, balls = box_balls(rng, 40)
        for k in range(40):
            (t,) = g(*(b[k] for b in balls))
            assert isinstance(t, ArbTruth) and not (t.yes and t.no)
            point = {
                s: float(random_point(rng, lo[k], hi[k]))
                for s, (lo, hi) in zip(SYMBOLS, floats, strict=True)
            }
            v = reference_truth(cond, point)
            if v is None:
                continue
            assert not (t.yes and not v) and not (t.no and v), (cond, point)
            decided += t.yes or t.no
    assert decided > 15


def test_overlapping_balls_are_unknown():
    (lt, ge) = arb_truth_lambdify([X, Y], [X < Y, X >= Y])(
        box_to_arb(0.0, 2.0), box_to_arb(1.0, 3.0)
    )
    assert lt.unknown and ge.unknown
    (lt,) = arb_truth_lambdify([X, Y], [X < Y])(box_to_arb(0.0, 1.0), box_to_arb(2.0, 3.0))
    assert lt.yes and not lt.no and (~lt).no
    with pytest.raises(TypeError):
        bool(lt)


def test_box_to_arb():
    b = box_to_arb(0.1, 0.3)
    lo, hi = ends(b)
    assert lo <= mpmath.mpf(0.1) and mpmath.mpf(0.3) <= hi
    assert box_to_arb(2.0, 2.0) == 2
    assert not box_to_arb(-np.inf, 1.0).is_finite()
    with pytest.raises(ArgumentError, match="NaN"):
        box_to_arb(np.nan, 1.0)
    with pytest.raises(ArgumentError, match="lo"):
        box_to_arb(2.0, 1.0)


def test_unsupported_and_bad_calls():
    with pytest.raises(NotImplementedError, match="cos"):
        arb_lambdify([X], [sp.cos(X)])
    with pytest.raises(NotImplementedError, match="Pow"):
        arb_lambdify([X], [X ** sp.Rational(2, 3)])
    f = arb_lambdify([X, Y], [X * Y])
    with pytest.raises(ArgumentError, match="expected 2"):
        f(arb(1))
    with pytest.raises(ArgumentError, match="arbs"):
        f("1", arb(2))
    assert f(2, 0.5)[0] == 1


def test_folded_roots_and_boolean_connectives():
    (r,) = arb_lambdify([X], [sp.sqrt(sp.sqrt(sp.Abs(X))) ** 3])(box_to_arb(-16.0, 1.0))
    lo, hi = exact_ends(r)
    assert lo <= 0 and 8 <= hi < 8 + Fraction(1, 10**6)
    g = arb_truth_lambdify([X, Y], [sp.ITE(X < 0, Y < 0, Y > 0), sp.Implies(X > 0, Y > 0)])
    ite, implies = g(box_to_arb(1.0, 2.0), box_to_arb(1.0, 2.0))
    assert ite.yes and implies.yes
    ite, implies = g(box_to_arb(1.0, 2.0), box_to_arb(-1.0, 1.0))
    assert ite.unknown and implies.unknown


def test_exact_end_division_by_a_divisor_touching_zero():
    """[a, b] / [0, h] with a >= 0 is [a / h, +inf] (0 is outside the domain), as in the float
    engine; sampled quotients stay inside; a divisor straddling 0 gives the whole line."""
    import numpy as np

    from canav_verify.intervals.arb_interval import ArbInterval

    rng = np.random.default_rng(5)
    for _ in range(300):
        a, b = sorted(rng.uniform(-3, 3, 2))
        h = float(rng.uniform(0.1, 2))
        for den in ((0.0, h), (-h, 0.0)):
            q = ArbInterval.from_floats(a, b) / ArbInterval.from_floats(*den)
            if a < 0 < b:
                assert q.whole
                continue
            assert not q.whole
            for t in rng.uniform(0, 1, 5):
                num = a + t * (b - a)
                d = den[0] + (0.05 + 0.95 * rng.uniform()) * (den[1] - den[0])
                if d == 0:
                    continue
                v = num / d
                assert float(q.lo) <= v <= float(q.hi), (a, b, den, v, q)
    assert (ArbInterval.from_floats(1.0, 2.0) / ArbInterval.from_floats(-1.0, 1.0)).whole
    assert (ArbInterval.from_floats(1.0, 2.0) / ArbInterval.from_floats(0.0, 0.0)).whole
    half = ArbInterval.from_floats(1.0, 2.0) / ArbInterval.from_floats(0.0, 4.0)
    assert float(half.lo) == 0.25 and float(half.hi) == float("inf")
    assert (half + ArbInterval.from_floats(1.0, 1.0)).whole  # an infinite end: whole line next


@pytest.mark.parametrize("arithmetic", ["ball", "interval"])
def test_unit_vector_on_a_box_touching_the_origin_matches_the_float_printer(arithmetic):
    """UnitX/UnitY on [0, a] x [0, 0] (a robot on a half axis through the target): [0, 1] and
    0, in the float printer (up to its one-ulp rounding) and in both arb arithmetics (the
    replay must be as tight to re-prove the engine's leaves there)."""
    import sympy as sp

    from canav_verify.intervals import Interval, arb_lambdify, interval_lambdify
    from canav_verify.intervals.arb_interval import ArbInterval
    from canav_verify.symbolic.functions import UnitX, UnitY

    a, b = sp.symbols("a b", real=True)
    exprs = [UnitX(a, b), UnitY(a, b)]
    fx, fy = interval_lambdify([a, b], exprs)(Interval(0.0, 0.47), Interval(0.0, 0.0))
    tiny = 1e-300  # the float printer rounds each result outward by one ulp
    assert -tiny <= float(fx.lo) <= 0.0 and float(fx.hi) == 1.0
    assert -tiny <= float(fy.lo) <= 0.0 <= float(fy.hi) <= tiny
    side = box_to_arb if arithmetic == "ball" else ArbInterval.from_floats
    ux, uy = arb_lambdify([a, b], exprs, arithmetic=arithmetic)(side(0.0, 0.47), side(0.0, 0.0))
    if arithmetic == "ball":
        assert uy.is_zero() and ux.contains(0) and ux.contains(1)
    else:
        assert float(uy.lo) == float(uy.hi) == 0.0
        assert float(ux.lo) == 0.0 and float(ux.hi) == 1.0
