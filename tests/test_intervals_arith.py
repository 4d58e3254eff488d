"""Soundness and known answers of the vectorized interval arithmetic (canav_verify.intervals.arith).

Two kinds of reference values:

* float point values on 10,000 random boxes (vectorized): the double nearest to the exact value
  lies in every double interval that contains the exact value, so ``lo <= fl(op(p)) <= hi`` is a
  necessary condition that covers singular boxes, overflow, underflow and infinite ends;
* exact values (``Fraction``, and exact comparisons for ``sqrt``), which also catch a missing
  outward step.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from canav_verify.errors import ArgumentError
from canav_verify.intervals import (
    Interval,
    as_interval,
    const,
    hull,
    iabs,
    imax,
    imin,
    intersect,
    pow_int,
    sqr,
    sqrt,
)
from canav_verify.intervals.rounding import round_down, round_up

DBL_MAX = float(np.finfo(np.float64).max)
TINY = 5e-324
N_BOXES = 10_000


# -- random boxes and points ---------------------------------------------------------------------
def _random_values(rng, n):
    """Doubles of every magnitude and sign, with the special values mixed in."""
    with np.errstate(all="ignore"):
        v = rng.choice([-1.0, 1.0], n) * 10.0 ** rng.uniform(-323, 308.2, n)
    kind = rng.integers(0, 10, n)
    v = np.where(kind == 0, rng.normal(0.0, 3.0, n), v)  # moderate values, many near 0
    specials = np.array([0.0, -0.0, np.inf, -np.inf, TINY, -TINY, DBL_MAX, -DBL_MAX, 1.0, -1.0])
    v = np.where(kind == 1, rng.choice(specials, n), v)
    return v


def random_boxes(rng, n=N_BOXES):
    """Random intervals: wide, narrow, degenerate, touching 0, huge, tiny, infinite ends."""
    a = _random_values(rng, n)
    b = _random_values(rng, n)
    kind = rng.integers(0, 6, n)
    with np.errstate(all="ignore"):
        b = np.where(kind == 0, a, b)  # points
        b = np.where(kind == 1, a + np.abs(a) * 1e-9 + 1e-300, b)  # narrow
        b = np.where(kind == 2, 0.0, b)  # touching 0
    b = np.where(np.isnan(b), a, b)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    keep = ~((lo == np.inf) | (hi == -np.inf))  # [inf, inf] holds no real point
    lo, hi = np.where(keep, lo, 0.0), np.where(keep, hi, 1.0)
    return Interval(lo, hi)


def random_points(rng, box: Interval):
    """One real (finite) point in each box: an end or a random interior point."""
    lo = np.maximum(box.lo, -DBL_MAX)
    hi = np.minimum(box.hi, DBL_MAX)
    u = rng.uniform(0.0, 1.0, box.shape)
    with np.errstate(all="ignore"):
        p = lo * (1.0 - u) + hi * u
    p = np.where(np.isfinite(p), p, rng.choice([-1.0, 0.0, 1.0], box.shape) * 1e300)
    which = rng.integers(0, 4, box.shape)
    p = np.where(which == 0, lo, np.where(which == 1, hi, p))
    return np.clip(p, lo, hi)


def assert_encloses(result: Interval, values, where=None):
    """Every non-NaN reference value (inf for an overflow) lies in its interval."""
    values = np.asarray(values, dtype=np.float64)
    ok = np.isnan(values) | ((result.lo <= values) & (values <= result.hi))
    if where is not None:
        ok |= ~where
    assert not np.isnan(result.lo).any() and not np.isnan(result.hi).any()
    assert (result.lo <= result.hi).all()
    bad = np.flatnonzero(~ok)
    assert bad.size == 0, (
        f"{bad.size} values outside: first at {bad[0]}: "
        f"[{result.lo.ravel()[bad[0]]!r}, {result.hi.ravel()[bad[0]]!r}] vs {values.ravel()[bad[0]]!r}"
    )


def assert_exact_inside(iv_lo, iv_hi, exact):
    lo, hi = float(iv_lo), float(iv_hi)
    assert (lo == -np.inf or Fraction(lo) <= exact) and (hi == np.inf or exact <= Fraction(hi)), (
        lo,
        hi,
        exact,
    )


# -- rounding ----------------------------------------------------------------------------------
def test_rounding_equals_nextafter():
    rng = np.random.default_rng(1)
    bits = rng.integers(-(2**63), 2**63 - 1, 20_000, dtype=np.int64).view(np.float64)
    specials = [0.0, -0.0, np.inf, -np.inf, TINY, -TINY, DBL_MAX, -DBL_MAX]
    x = np.concatenate([bits, _random_values(rng, 20_000), specials])
    x = x[~np.isnan(x)]
    with np.errstate(all="ignore"):
        assert (round_up(x) == np.nextafter(x, np.inf)).all()
        assert (round_down(x) == np.nextafter(x, -np.inf)).all()
        for v in specials:  # 0-d path
            assert round_up(v) == np.nextafter(v, np.inf)
            assert round_down(np.asarray(v)) == np.nextafter(v, -np.inf)
    assert round_up(-0.0) == TINY and round_down(0.0) == -TINY


def test_signed_zero_from_min_max_is_still_enclosed():
    # Regression: an underflowing negative quotient gives -0.0, a positive one +0.0, and
    # np.minimum may return either zero; rounding must not rely on the sign of zero.
    a = Interval(-1e-200, 1e-200)
    b = Interval(1e200, 1e200)
    r = a / b
    assert r.lo < 0 < r.hi
    r = Interval(-1e-200, 1e-200) * Interval(1e-200, 1e-200)
    assert r.lo < 0 < r.hi


# -- primitives on 10,000 random boxes ----------------------------------------------------------
BINARY = {
    "add": (lambda a, b: a + b, np.add),
    "sub": (lambda a, b: a - b, np.subtract),
    "mul": (lambda a, b: a * b, np.multiply),
    "div": (lambda a, b: a / b, np.divide),
    "min": (imin, np.minimum),
    "max": (imax, np.maximum),
}


@pytest.mark.parametrize("name", sorted(BINARY))
def test_binary_primitives_enclose_point_values(name):
    iv_op, np_op = BINARY[name]
    rng = np.random.default_rng(sum(map(ord, name)))
    a, b = random_boxes(rng), random_boxes(rng)
    result = iv_op(a, b)
    for _ in range(4):
        pa, pb = random_points(rng, a), random_points(rng, b)
        with np.errstate(all="ignore"):
            ref = np_op(pa, pb)
        defined = pb != 0 if name == "div" else None  # x / 0 is outside the domain
        assert_encloses(result, ref, defined)


@pytest.mark.parametrize("name", ["add", "sub", "mul", "div"])
def test_scalar_operands_enclose_point_values(name):
    iv_op, np_op = BINARY[name]
    rng = np.random.default_rng(7)
    a = random_boxes(rng)
    for c in (3.0, -0.1, 1e-310, -1e300, 1.0, 7):
        pa = random_points(rng, a)
        with np.errstate(all="ignore"):
            assert_encloses(iv_op(a, c), np_op(pa, float(c)))
            ref = np_op(float(c), pa)
        assert_encloses(iv_op(c, a), ref, pa != 0 if name == "div" else None)


EXACT = {
    "add": lambda x, y: x + y,
    "sub": lambda x, y: x - y,
    "mul": lambda x, y: x * y,
    "div": lambda x, y: x / y,
}


UNARY = {
    "neg": (lambda x: -x, np.negative),
    "sqr": (sqr, np.square),
    "abs": (iabs, np.abs),
    "sqrt": (sqrt, np.sqrt),
}


@pytest.mark.parametrize("name", sorted(UNARY))
def test_unary_primitives_enclose_point_values(name):
    iv_op, np_op = UNARY[name]
    rng = np.random.default_rng(len(name))
    x = random_boxes(rng)
    result = iv_op(x)
    for _ in range(4):
        p = random_points(rng, x)
        with np.errstate(all="ignore"):
            assert_encloses(result, np_op(p))


POWERS = [-4, -3, -2, -1, 0, 1, 2, 3, 4, 5, 6, 7]


@pytest.mark.parametrize("n", POWERS)
def test_pow_int_encloses_point_values(n):
    rng = np.random.default_rng(100 + n)
    x = random_boxes(rng)
    result = pow_int(x, n)
    if n > 0 and n % 2 == 0:
        assert (result.lo >= 0).all()
    for _ in range(3):
        p = random_points(rng, x)
        with np.errstate(all="ignore"):
            ref = np.power(p, float(n))
            # libm pow is faithful, not correctly rounded: compare with its neighbours (the exact
            # test below checks tightness).
            ref_lo, ref_hi = np.nextafter(ref, -np.inf), np.nextafter(ref, np.inf)
        ok = np.isnan(ref) | ((result.lo <= ref_hi) & (ref_lo <= result.hi))
        if n < 0:
            ok |= p == 0
        assert ok.all(), np.flatnonzero(~ok)[:5]


def test_pow_int_encloses_exact_powers():
    rng = np.random.default_rng(99)
    x = _finite_boxes(rng, 400)
    p = random_points(rng, x)
    for n in POWERS:
        r = pow_int(x, n)
        for k in range(400):
            if not (n < 0 and p[k] == 0):
                assert_exact_inside(r.lo[k], r.hi[k], Fraction(p[k]) ** n)


def test_results_never_contain_nan_on_singular_boxes():
    singular = Interval([-np.inf, 0.0, -1.0, 0.0, -np.inf], [np.inf, 0.0, 1.0, np.inf, 0.0])
    for r in [
        singular + singular,
        singular - singular,
        singular * singular,
        singular / singular,
        sqrt(singular),
        sqr(singular),
        pow_int(singular, -3),
        singular * 0.0,
    ]:
        assert not np.isnan(r.lo).any() and not np.isnan(r.hi).any()
        assert (r.lo <= r.hi).all()


# -- exact references ----------------------------------------------------------------------------
def _finite_boxes(rng, n):
    box = random_boxes(rng, n)
    lo = np.clip(box.lo, -DBL_MAX, DBL_MAX)
    hi = np.clip(box.hi, -DBL_MAX, DBL_MAX)
    return Interval(lo, hi)


@pytest.mark.parametrize("name", sorted(EXACT))
def test_arithmetic_encloses_exact_rational_values(name):
    rng = np.random.default_rng(11)
    a, b = _finite_boxes(rng, 300), _finite_boxes(rng, 300)
    r = BINARY[name][0](a, b)
    for _ in range(2):
        pa, pb = random_points(rng, a), random_points(rng, b)
        for k in range(300):
            if name == "div" and pb[k] == 0:
                continue
            assert_exact_inside(r.lo[k], r.hi[k], EXACT[name](Fraction(pa[k]), Fraction(pb[k])))


def test_point_boxes_are_widened_by_one_ulp_on_inexact_results():
    third = Interval.point(1.0) / 3.0
    nearest = 1.0 / 3.0
    assert third.lo == np.nextafter(nearest, 0.0) and third.hi == np.nextafter(nearest, 1.0)
    assert_exact_inside(third.lo, third.hi, Fraction(1, 3))
    r = Interval.point(0.1) * Interval.point(0.1)
    assert_exact_inside(r.lo, r.hi, Fraction(0.1) ** 2)
    assert r.hi > r.lo


def _sqrt_inside(lo: float, hi: float, q: Fraction) -> bool:
    """Exact test of lo <= sqrt(q) <= hi for q >= 0."""
    ok_lo = lo <= 0 or Fraction(lo) ** 2 <= q
    ok_hi = hi == np.inf or (hi >= 0 and q <= Fraction(hi) ** 2)
    return ok_lo and ok_hi


def test_sqrt_encloses_exact_roots():
    rng = np.random.default_rng(12)
    x = _finite_boxes(rng, 2000)
    r = sqrt(x)
    p = random_points(rng, x)
    for k in np.flatnonzero(p >= 0):
        assert _sqrt_inside(float(r.lo[k]), float(r.hi[k]), Fraction(p[k]))


finite = st.floats(allow_nan=False, allow_infinity=False, allow_subnormal=True)
ends = st.floats(allow_nan=False, allow_infinity=True, allow_subnormal=True)


@st.composite
def box_and_point(draw):
    a, b = sorted([draw(ends), draw(ends)])
    if a == np.inf or b == -np.inf:
        a, b = -1.0, 1.0
    u = draw(st.floats(0.0, 1.0))
    lo, hi = max(a, -DBL_MAX), min(b, DBL_MAX)
    p = min(max(lo + (hi - lo) * u if np.isfinite(hi - lo) else lo * (1 - u) + hi * u, lo), hi)
    return Interval(a, b), draw(st.sampled_from([lo, hi, p]))


@settings(max_examples=60, deadline=None)
@given(box_and_point(), box_and_point(), st.sampled_from(sorted(EXACT)))
def test_hypothesis_exact_enclosure(xa, xb, name):
    (a, pa), (b, pb) = xa, xb
    if name == "div" and pb == 0:
        return
    r = BINARY[name][0](a, b)
    assert_exact_inside(r.lo, r.hi, EXACT[name](Fraction(pa), Fraction(pb)))


@settings(max_examples=40, deadline=None)
@given(box_and_point(), st.integers(-5, 7))
def test_hypothesis_pow_and_sqrt(xp, n):
    x, p = xp
    if not (n < 0 and p == 0):
        r = pow_int(x, n)
        assert_exact_inside(r.lo, r.hi, Fraction(p) ** n)
    if p >= 0:
        s = sqrt(x)
        assert _sqrt_inside(float(s.lo), float(s.hi), Fraction(p))


# -- known answers -------------------------------------------------------------------------------
def test_sqr_has_no_dependency_effect():
    r = sqr(Interval(-1.0, 1.0))
    assert r.lo == 0.0 and r.hi == np.nextafter(1.0, 2.0)
    m = Interval(-1.0, 1.0) * Interval(-1.0, 1.0)
    assert m.lo < 0  # the product of independent intervals, for contrast
    assert sqr(Interval(-3.0, -2.0)).lo == np.nextafter(4.0, 0.0)


def test_sqrt_clamps_at_zero_and_never_gives_nan():
    assert sqrt(Interval(0.0, 4.0)).lo == 0.0
    assert sqrt(Interval(-1e-300, 4.0)).lo == 0.0
    r = sqrt(Interval(-3.0, -1.0))  # no real root: documented as [0, inf]
    assert (float(r.lo), float(r.hi)) == (0.0, np.inf)
    s = sqrt(Interval(-0.0, 1.0))
    assert s.lo == 0.0 and not np.signbit(s.lo)


def test_division_by_intervals_containing_zero():
    def ends(iv):
        return float(iv.lo), float(iv.hi)

    assert ends(1.0 / Interval(-1.0, 1.0)) == (-np.inf, np.inf)
    lo, hi = ends(1.0 / Interval(0.0, 2.0))
    assert hi == np.inf and lo == np.nextafter(0.5, 0.0)
    lo, hi = ends(Interval(1.0, 2.0) / Interval(-2.0, 0.0))
    assert lo == -np.inf and hi == np.nextafter(-0.5, 0.0)
    assert ends(Interval(-1.0, 2.0) / Interval(0.0, 1.0)) == (-np.inf, np.inf)
    assert ends(Interval(0.0, 0.0) / Interval(0.0, 1.0)) == (0.0, 0.0)  # 0 / (0, 1] = 0 exactly
    assert ends(Interval(1.0, 1.0) / Interval(0.0, 0.0)) == (-np.inf, np.inf)
    assert ends(Interval(1.0, 1.0) / 0.0) == (-np.inf, np.inf)


def test_nan_producing_ends_give_the_whole_line():
    whole = (-np.inf, np.inf)
    inf = Interval(np.inf, np.inf)
    assert (float((inf - inf).lo), float((inf - inf).hi)) == whole
    z = Interval(-TINY, 0.0) * Interval(1.0, np.inf)  # 0 * inf
    assert (float(z.lo), float(z.hi)) == whole
    z = Interval(0.0, 0.0) * Interval(1.0, np.inf)  # except for an exactly zero factor
    assert (float(z.lo), float(z.hi)) == (0.0, 0.0)
    q = Interval(1.0, np.inf) / Interval(1.0, np.inf)  # inf / inf
    assert (float(q.lo), float(q.hi)) == whole


def test_pow_int_known_answers():
    r = pow_int(Interval(-2.0, 3.0), 3)
    assert r.lo <= -8 <= r.lo + 1e-12 and r.hi >= 27 >= r.hi - 1e-12
    r = pow_int(Interval(-2.0, 3.0), 4)
    assert r.lo == 0.0 and r.hi >= 81
    r = pow_int(Interval(-1.0, 1.0), -2)
    assert r.lo <= 1.0 and r.hi == np.inf
    one = pow_int(Interval(-np.inf, np.inf), 0)
    assert float(one.lo) == float(one.hi) == 1.0
    with pytest.raises(ArgumentError, match="n"):
        pow_int(Interval(0.0, 1.0), 1.5)


def test_exact_operations_are_not_widened():
    x = Interval(-3.0, 1.0)
    y = Interval(0.5, 2.0)
    assert (float(iabs(x).lo), float(iabs(x).hi)) == (0.0, 3.0)
    assert (float(iabs(y).lo), float(iabs(y).hi)) == (0.5, 2.0)
    assert (float(imin(x, y).lo), float(imin(x, y).hi)) == (-3.0, 1.0)
    assert (float(imax(x, y).lo), float(imax(x, y).hi)) == (0.5, 2.0)
    assert (float(hull(x, y).lo), float(hull(x, y).hi)) == (-3.0, 2.0)
    assert (float(intersect(x, y).lo), float(intersect(x, y).hi)) == (0.5, 1.0)
    assert intersect(Interval(0.0, 1.0), Interval(2.0, 3.0)).is_empty()
    assert (float((-x).lo), float((-x).hi)) == (-1.0, 3.0)
    assert (x + 0.0) is x and (x * 1.0) is x


def test_constants_enclose_their_exact_values():
    c = const("0.3")
    assert Fraction(float(c.lo)) < Fraction(3, 10) < Fraction(float(c.hi))
    assert c.hi == np.nextafter(c.lo, 1.0)  # adjacent doubles
    c = const(sp.Rational(17, 10))
    assert Fraction(float(c.lo)) < Fraction(17, 10) < Fraction(float(c.hi))
    c = const(Fraction(1, 3))
    assert Fraction(float(c.lo)) < Fraction(1, 3) < Fraction(float(c.hi))
    for value, double in (
        (0.5, 0.5),
        ("0.25", 0.25),
        (sp.Integer(7), 7.0),
        (2**60, 2.0**60),
        (-3, -3.0),
        (sp.Float(0.5), 0.5),
        ("3/4", 0.75),
    ):
        c = const(value)
        assert float(c.lo) == float(c.hi) == double
    c = const(sp.Float(0.3))  # both the stored double and the decimal 3/10
    assert Fraction(float(c.lo)) <= Fraction(0.3) <= Fraction(float(c.hi))
    assert Fraction(float(c.lo)) <= Fraction(3, 10) <= Fraction(float(c.hi))
    c = const(2**53 + 1)
    assert Fraction(float(c.lo)) < 2**53 + 1 < Fraction(float(c.hi))
    c = const(10**400)
    assert float(c.lo) == DBL_MAX and float(c.hi) == np.inf
    c = const("-1e-400")
    assert float(c.lo) == -TINY and float(c.hi) == 0.0
    for bad in (True, "abc", float("nan"), float("inf"), sp.pi, object()):
        with pytest.raises(ArgumentError):
            const(bad)


def test_big_int_operands_are_enclosed():
    r = Interval.point(0.0) + (2**53 + 1)
    assert Fraction(float(r.lo)) < 2**53 + 1 < Fraction(float(r.hi))


# -- the Interval object -------------------------------------------------------------------------
def test_construction_validates_and_names_the_parameter():
    with pytest.raises(ArgumentError, match="lo"):
        Interval([0.0, np.nan], [1.0, 2.0])
    with pytest.raises(ArgumentError, match="hi"):
        Interval(0.0, np.nan)
    with pytest.raises(ArgumentError, match="lo: must be <= hi"):
        Interval([0.0, 3.0], [1.0, 2.0])
    with pytest.raises(ArgumentError, match="hi"):
        Interval(np.zeros(3), np.zeros(4))
    with pytest.raises(ArgumentError, match="lo"):
        Interval("a", 1.0)
    with pytest.raises(ArgumentError):
        as_interval("x")


def test_intervals_are_immutable_and_copy_their_input():
    lo = np.array([0.0, 1.0])
    x = Interval(lo, 2.0)
    lo[0] = -5.0
    assert x.lo[0] == 0.0 and x.shape == (2,) and x.hi.shape == (2,)
    with pytest.raises(AttributeError):
        x.lo = lo
    for arr in (x.lo, x.hi, (x + x).lo, sqr(x).hi, (x / x).lo, x[0].lo):
        with pytest.raises(ValueError):
            arr[...] = 0.0
    with pytest.raises(TypeError):
        bool(x)


def test_scalars_are_zero_dimensional_and_broadcast():
    x = Interval(1.0, 2.0)
    assert x.shape == () and isinstance(x.lo, np.ndarray)
    for r in (x + x, x * 3.0, sqrt(x), pow_int(x, 3), 1.0 / x, sqr(x)):
        assert isinstance(r.lo, np.ndarray) and r.shape == ()
    y = x + Interval(np.zeros(3), np.ones(3))
    assert y.shape == (3,)
    z = np.array([1.0, 2.0]) + x  # numpy defers to Interval.__radd__
    assert isinstance(z, Interval) and z.shape == (2,)


def test_width_mid_contains():
    x = Interval([0.0, -np.inf, 1.0, -np.inf], [1.0, np.inf, np.inf, 2.0])
    assert x.width()[0] >= 1.0 and x.width()[1] == np.inf
    assert Interval([np.inf, -np.inf], [np.inf, -np.inf]).width().tolist() == [5e-324, 5e-324]
    m = x.mid()
    assert m.tolist() == [0.5, 0.0, 1.0, 2.0]
    assert x.contains(m).all()
    assert x.contains([2.0, 5.0, 0.0, 3.0]).tolist() == [False, True, False, False]
    big = Interval(-DBL_MAX, DBL_MAX)
    assert float(big.mid()) == 0.0 and float(Interval(DBL_MAX, DBL_MAX).mid()) == DBL_MAX
