"""The SymPy -> interval printer: enclosure of 50-digit values at random points of random boxes,
known answers, constants, CSE, errors."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import sympy as sp
from test_intervals_reference import (
    SYMBOLS,
    X,
    Y,
    Z,
    inside,
    random_box_ends,
    random_condition,
    random_expression,
    random_point,
    reference,
    reference_truth,
)

import canav_verify.intervals.printer as printer
from canav_verify.errors import ArgumentError
from canav_verify.intervals import Interval, Truth, interval_lambdify, truth_lambdify
from canav_verify.symbolic.functions import UnitX, UnitY

N_BOXES = 150


def boxes(rng, n=N_BOXES, dim=3):
    ends = [random_box_ends(rng, n) for _ in range(dim)]
    return [Interval(lo, hi) for lo, hi in ends]


def check_enclosure(expr, args, ivs, rng, points_per_box=2):
    """Every 50-digit value at sampled points of each box lies in the enclosure."""
    (out,) = interval_lambdify(args, [expr])(*ivs)
    assert not np.isnan(out.lo).any() and not np.isnan(out.hi).any()
    checked = 0
    for k in range(out.size):
        for _ in range(points_per_box):
            point = {
                s: float(random_point(rng, iv.lo[k], iv.hi[k]))
                for s, iv in zip(args, ivs, strict=True)
            }
            v = reference(expr, point)
            if v is None:
                continue
            checked += 1
            assert inside(out.lo[k], out.hi[k], v), (expr, point, out.lo[k], out.hi[k], v)
    return checked


@pytest.mark.parametrize("seed", range(12))
def test_random_expressions_enclose_50_digit_values(seed):
    rng = np.random.default_rng(seed)
    checked = 0
    for _ in range(3):
        expr = random_expression(rng, 3)
        checked += check_enclosure(expr, SYMBOLS, boxes(rng, 60), rng)
    assert checked > 100


def j_like():
    q1x, q1y, q2x, q2y, xx, xy = syms = sp.symbols("q1x q1y q2x q2y xx xy", real=True)
    J = (sp.sqrt((q1x - xx) ** 2 + (q1y - xy) ** 2) - 5) ** 2 + 10 * sp.Max(
        0, 8 - sp.sqrt((q1x - q2x) ** 2 + (q1y - q2y) ** 2)
    ) ** 3
    return syms, J


def test_j_like_expression_encloses_and_is_tight_on_points():
    syms, J = j_like()
    rng = np.random.default_rng(42)
    ivs = []
    for _ in syms:
        c = rng.uniform(-10, 10, N_BOXES)
        h = rng.uniform(0, 2, N_BOXES) * (rng.random(N_BOXES) < 0.8)
        ivs.append(Interval(c - h, c + h))
    assert check_enclosure(J, syms, ivs, rng) > 250
    source = interval_lambdify(syms, [J]).source
    assert "(q1x - xx)" in source and "(8.0 - _sqrt(" in source and "_t0" not in source
    # point boxes: the enclosure is a few ulps wide around the true value
    pts = [Interval.point(iv.lo) for iv in ivs]
    (out,) = interval_lambdify(syms, [J])(*pts)
    for k in range(N_BOXES):
        v = float(reference(J, {s: float(p.lo[k]) for s, p in zip(syms, pts, strict=True)}))
        assert out.lo[k] <= v <= out.hi[k]
        # cancellation in (n - 5) and the cube amplify the per-operation ulps: relative 1e-12
        assert out.hi[k] - out.lo[k] <= 1e-12 * max(abs(v), 1.0)


def test_known_range_of_a_monotone_expression():
    # increasing in x, y, z on z >= 0: the exact range over a box is [f(lo), f(hi)]
    f = X**3 + 2 * Y + sp.sqrt(Z) + sp.Rational(17, 10) + Y**5
    g = interval_lambdify([X, Y, Z], [f])
    rng = np.random.default_rng(3)
    lo = [rng.uniform(-3, 3, 50), rng.uniform(-3, 3, 50), rng.uniform(0, 3, 50)]
    hi = [a + rng.uniform(0, 1, 50) for a in lo]
    (out,) = g(*(Interval(a, b) for a, b in zip(lo, hi, strict=True)))
    for k in range(50):
        fmin = reference(f, {X: lo[0][k], Y: lo[1][k], Z: lo[2][k]})
        fmax = reference(f, {X: hi[0][k], Y: hi[1][k], Z: hi[2][k]})
        assert inside(out.lo[k], out.hi[k], fmin) and inside(out.lo[k], out.hi[k], fmax)
        width = float(fmax - fmin)
        assert out.hi[k] - out.lo[k] <= width + 1e-12 * max(1.0, abs(float(fmax)))  # no dependency
    # point boxes: a few ulps around the exact value
    (pts,) = g(*(Interval.point(a) for a in lo))
    for k in range(50):
        v = float(reference(f, {X: lo[0][k], Y: lo[1][k], Z: lo[2][k]}))
        assert pts.lo[k] <= v <= pts.hi[k]
        x, y, z = lo[0][k], lo[1][k], lo[2][k]
        scale = abs(x) ** 3 + 2 * abs(y) + np.sqrt(z) + 1.7 + abs(y) ** 5  # sum of |terms|
        # each of the 11 operations widens by at most 2 ulps (nearest + outward step)
        assert pts.hi[k] - pts.lo[k] <= 2 * 11 * np.spacing(scale)


def test_piecewise_and_heaviside():
    pw = sp.Piecewise((X**2, X < 0), (1 - X, sp.And(X >= 0, Y > 1)), (sp.Heaviside(Y - 2), True))
    g = interval_lambdify([X, Y], [pw, sp.Heaviside(X), sp.Heaviside(X, 1)])
    p, h, h1 = g(
        Interval([-2.0, 0.5, 0.5, -1.0], [-1.0, 0.7, 0.7, 1.0]),
        Interval([0.0, 3.0, 0.0, 0.0], [0.0, 4.0, 0.5, 3.0]),
    )
    assert (p.lo[0] <= 1.0 and 4.0 <= p.hi[0]) and p.hi[0] - p.lo[0] < 3.0 + 1e-12  # x**2 only
    assert p.lo[1] <= 0.3 and 0.5 <= p.hi[1] <= 0.5 + 1e-15  # 1 - x only
    assert (float(p.lo[2]), float(p.hi[2])) == (0.0, 0.0)  # Heaviside(y - 2) with y < 2
    assert p.lo[3] <= 0.0 and p.hi[3] >= 1.0  # every branch possible
    assert h.lo.tolist() == [0.0, 1.0, 1.0, 0.0] and h.hi.tolist() == [0.0, 1.0, 1.0, 1.0]
    (at_zero,) = interval_lambdify([X], [sp.Heaviside(X, 1) + sp.Heaviside(X)])(0.0)
    assert at_zero.lo <= 1.5 <= at_zero.hi
    rng = np.random.default_rng(5)
    assert check_enclosure(pw, [X, Y], boxes(rng, dim=2), rng) > 150
    assert h1.lo[3] == 0.0 and h1.hi[3] == 1.0


@pytest.mark.parametrize("unit", [UnitX, UnitY])
def test_unit_vectors_at_boxes_containing_the_origin(unit):
    rng = np.random.default_rng(9)
    e = unit(X - Y, Z)
    n = 200
    lo_h = rng.uniform(0, 1, (3, n))
    ivs = [Interval(-lo_h[0], lo_h[1]), Interval(-lo_h[1], lo_h[2]), Interval(-lo_h[2], lo_h[0])]
    (out,) = interval_lambdify([X, Y, Z], [e])(*ivs)
    assert (out.lo >= -1).all() and (out.hi <= 1).all()
    assert ((out.lo <= 0) & (out.hi >= 0)).all()
    assert check_enclosure(e, [X, Y, Z], ivs, rng) > 300
    (at_origin,) = interval_lambdify([X, Y], [unit(X, Y)])(0.0, 0.0)
    assert at_origin.lo <= 0.0 <= at_origin.hi  # the value 0 assigned at the origin
    (through,) = interval_lambdify([X, Y], [unit(X, Y)])(Interval(-1.0, 1.0), Interval(-1.0, 1.0))
    assert (float(through.lo), float(through.hi)) == (-1.0, 1.0)


def test_constants_are_enclosed_exactly():
    g = interval_lambdify([X], [sp.Float(0.3) * X, sp.Rational(17, 10) * X, sp.Float("0.5") + X])
    assert "_k0 = _iv(" in g.source  # hoisted, with explicit end points
    a, b, c = g(1.0)
    for iv, exact in ((a, Fraction(3, 10)), (a, Fraction(0.3)), (b, Fraction(17, 10))):
        assert Fraction(float(iv.lo)) <= exact <= Fraction(float(iv.hi))
        assert iv.hi - iv.lo <= 4 * np.spacing(float(exact))
    assert (float(c.lo), float(c.hi)) == (np.nextafter(1.5, 0), np.nextafter(1.5, 2))
    (big,) = interval_lambdify([X], [X + 10**20 + 1])(0.0)
    assert Fraction(float(big.lo)) <= 10**20 + 1 <= Fraction(float(big.hi))


def test_cse_shares_subexpressions_and_source_is_inspectable():
    e = sp.sqrt((X - Y) ** 2 + 1) + 1 / sp.sqrt((X - Y) ** 2 + 1)
    with_cse = interval_lambdify([X, Y], [e, (X - Y) ** 2], name="pair")
    without = interval_lambdify([X, Y], [e], cse=False)
    assert "_t0 =" in with_cse.source and "_t0" not in without.source
    assert (
        with_cse.source.startswith("# interval enclosure") and "def pair(x, y):" in with_cse.source
    )
    a = with_cse(Interval(0.0, 1.0), 2.0)[0]
    b = without(Interval(0.0, 1.0), 2.0)[0]
    assert a.lo <= b.hi and b.lo <= a.hi
    assert with_cse.args == (X, Y) and len(with_cse.exprs) == 2


def test_calls_broadcast_and_accept_floats():
    g = interval_lambdify([X, Y], [X * Y, sp.Integer(3)])
    xy, three = g(Interval(np.zeros(4), np.ones(4)), 2.0)
    assert xy.shape == three.shape == (4,)
    assert (three.lo == 3.0).all() and (three.hi == 3.0).all()
    s, _ = g(1.0, 2.0)
    assert s.shape == () and s.lo <= 2.0 <= s.hi
    with pytest.raises(ArgumentError, match="expected 2"):
        g(1.0)
    with pytest.raises(ArgumentError, match="intervals"):
        g("a", 1.0)


def test_large_batches_are_chunked_transparently(monkeypatch):
    syms, J = j_like()
    g = interval_lambdify(syms, [J])
    rng = np.random.default_rng(1)
    ivs = [Interval(c, c + 0.1) for c in rng.uniform(-5, 5, (6, 2, 25))]
    whole = g(*ivs)[0]
    monkeypatch.setattr(printer, "CHUNK", 7)
    chunked = g(*ivs)[0]
    assert chunked.shape == (2, 25)
    assert np.array_equal(whole.lo, chunked.lo) and np.array_equal(whole.hi, chunked.hi)
    t = truth_lambdify(syms, [J > 100])
    truth_chunked = t(*ivs)[0]
    monkeypatch.setattr(printer, "CHUNK", 1 << 16)
    truth_whole = t(*ivs)[0]
    assert np.array_equal(truth_chunked.yes, truth_whole.yes) and truth_whole.yes.shape == (2, 25)


def test_unsupported_nodes_and_bad_arguments():
    with pytest.raises(NotImplementedError, match="sin"):
        interval_lambdify([X], [sp.sin(X)])
    # a rational power other than p/2**k is exp(e log x) (issue 17): sound, not refused
    cube = interval_lambdify([X], [X ** sp.Rational(1, 3)])(Interval(1.0, 8.0))[0]
    assert float(cube.lo) <= 1.0 and float(cube.hi) >= 2.0 and float(cube.hi) < 2.0 + 1e-12
    with pytest.raises(NotImplementedError, match="gamma"):
        interval_lambdify([X], [sp.gamma(X)])
    with pytest.raises(NotImplementedError, match="EulerGamma"):
        interval_lambdify([X], [sp.EulerGamma * X])
    # nodes SymPy's other printers know (the CodePrinter base) are not silently printed
    for node, name in ((sp.Integral(X, Y), "Integral"), (sp.oo + X, "Infinity"),
                       (sp.Derivative(sp.Function("u")(X), X), "Derivative"),
                       (sp.Sum(X, (Y, 1, 3)), "Sum"), (sp.Dummy("d") * sp.zoo, "ComplexInfinity")):
        with pytest.raises(NotImplementedError, match=name):
            interval_lambdify(sorted(node.free_symbols, key=str), [node])
    with pytest.raises(NotImplementedError, match="StrictGreaterThan"):  # a condition as number
        interval_lambdify([X], [sp.Piecewise((X > 0, X > 1), (X, True))])
    with pytest.raises(ArgumentError, match="free symbols not in args: y"):
        interval_lambdify([X], [X + Y])
    with pytest.raises(ArgumentError, match="distinct"):
        interval_lambdify([X, X], [X])
    with pytest.raises(ArgumentError, match="args"):
        interval_lambdify(["x"], [X])
    with pytest.raises(ArgumentError, match="name"):
        interval_lambdify([X], [X], name="not valid")
    with pytest.raises(ArgumentError, match="exprs"):
        interval_lambdify([X], [X < 1])
    with pytest.raises(ArgumentError, match="conditions"):
        truth_lambdify([X], [X + 1])


def test_symbol_names_that_are_not_identifiers():
    a, b = sp.Symbol("beta_{12}"), sp.Symbol("lambda")
    g = interval_lambdify([a, b], [a * b + 1])
    assert "def f(_a0, _a1):" in g.source
    (r,) = g(2.0, 3.0)
    assert r.lo <= 7.0 <= r.hi


# -- conditions --------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", range(4))
def test_random_conditions_never_decide_wrongly(seed):
    rng = np.random.default_rng(100 + seed)
    decided = 0
    for _ in range(4):
        cond = random_condition(rng, 2)
        ivs = boxes(rng, 60)
        (t,) = truth_lambdify(SYMBOLS, [cond])(*ivs)
        assert isinstance(t, Truth) and not (t.yes & t.no).any()
        for k in range(60):
            point = {
                s: float(random_point(rng, iv.lo[k], iv.hi[k]))
                for s, iv in zip(SYMBOLS, ivs, strict=True)
            }
            v = reference_truth(cond, point)
            if v is None:
                continue
            assert not (t.yes[k] and not v) and not (t.no[k] and v), (cond, point)
            decided += bool(t.yes[k] or t.no[k])
    assert decided > 20


def test_region_constraint_example():
    beta, eps = sp.Symbol("beta_ij"), sp.Float("0.3")
    t = truth_lambdify(
        [beta, X], [beta < eps, sp.And(beta < eps, X > 0), sp.Not(beta >= eps) | sp.true]
    )
    small, both, true = t(Interval([0.0, 0.2, 0.31], [0.1, 0.4, 0.5]), Interval(1.0, 2.0))
    assert small.yes.tolist() == [True, False, False] and small.no.tolist() == [False, False, True]
    assert both.yes.tolist() == small.yes.tolist()
    assert true.yes.all()
    (exact,) = truth_lambdify([beta], [beta < eps])(Interval(0.3, 0.3))
    assert exact.unknown  # 0.3 the double vs 3/10 the decimal: not decided


def test_folded_roots_and_boolean_connectives():
    e = sp.sqrt(sp.sqrt(sp.Abs(X))) ** 3  # SymPy folds this to Abs(x)**(3/4)
    assert e.exp == sp.Rational(3, 4)
    (r,) = interval_lambdify([X], [e])(Interval(-16.0, 1.0))
    assert r.lo <= 0.0 and 8.0 <= r.hi < 8.0 + 1e-12
    t = truth_lambdify(
        [X, Y], [sp.ITE(X < 0, Y < 0, Y > 0), sp.Xor(X < 0, Y < 0), sp.Implies(X > 0, Y > 0)]
    )
    ite, xor, implies = t(
        Interval([-2.0, 1.0, 1.0], [-1.0, 2.0, 2.0]), Interval([-3.0, 1.0, -1.0], [-2.0, 2.0, 1.0])
    )
    assert ite.yes.tolist() == [True, True, False] and ite.unknown[2]
    assert xor.no.tolist() == [True, True, False]
    assert implies.yes.tolist() == [True, True, False]
