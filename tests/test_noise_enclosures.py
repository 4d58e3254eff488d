"""Enclosures of exp, log, log10, b**x and erfc (eq 51) against mpmath at 50 digits."""

from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest
import sympy as sp
from flint import arb

from canav_verify.intervals import Interval, interval_lambdify
from canav_verify.intervals.arb_interval import ArbInterval
from canav_verify.intervals.arb_printer import arb_lambdify, box_to_arb
from canav_verify.intervals.elementary import (
    LN2,
    LN10,
    PI,
    SQRT_PI,
    erfc,
    exp,
    log,
    log10,
    pow_const,
)

mp.mp.dps = 50
X, Y = sp.symbols("x y", real=True)


def _mp(v: float):
    return mp.mpf(float(v))


def _arb_mp(a: arb):
    return mp.mpf(a.str(60, radius=False))


def _in_ball(ball: arb, value) -> bool:
    return _arb_mp(ball.lower()) <= value <= _arb_mp(ball.upper())


def _in_ai(ai: ArbInterval, value) -> bool:
    return _arb_mp(ai.lo) <= value <= _arb_mp(ai.hi)


def _contains(iv: Interval, k: int, value) -> bool:
    return _mp(iv.lo.ravel()[k]) <= value <= _mp(iv.hi.ravel()[k])


def _random_intervals(rng, lo, hi, n, edges):
    """n random intervals in [lo, hi] plus degenerate ones at the domain's edges."""
    a = rng.uniform(lo, hi, n)
    b = rng.uniform(lo, hi, n)
    e = np.asarray(edges, dtype=float)
    return np.concatenate([np.minimum(a, b), e]), np.concatenate([np.maximum(a, b), e])


def _check(fn, mfn, lo, hi, rng, *, rel=1e-12, abs_=1e-15):
    """Every end and a random interior point is contained; the width is small."""
    iv = fn(Interval(lo, hi))
    for k in range(lo.size):
        for t in (lo[k], hi[k], rng.uniform(lo[k], hi[k])):
            v = mfn(_mp(t))
            assert _contains(iv, k, v), (fn.__name__, t, iv[k], v)
        top = max(abs(mfn(_mp(lo[k]))), abs(mfn(_mp(hi[k]))))
        true_w = abs(mfn(_mp(hi[k])) - mfn(_mp(lo[k])))
        if np.isfinite(iv.hi[k]) and np.isfinite(iv.lo[k]):
            assert _mp(iv.hi[k]) - _mp(iv.lo[k]) <= true_w + rel * top + abs_, (t, iv[k])


def test_constants_enclose_the_true_values():
    for ends, value in ((LN2, mp.log(2)), (LN10, mp.log(10)), (PI, mp.pi),
                        (SQRT_PI, mp.sqrt(mp.pi))):
        assert _mp(ends[0]) < value < _mp(ends[1])
        assert ends[1] - ends[0] <= 4 * np.spacing(ends[0])


def test_exp_against_mpmath_including_overflow_and_underflow():
    rng = np.random.default_rng(11)
    edges = [0.0, -745.13, -745.14, -746.0, 709.78, -1e-300, 1e-300, -0.00135, 0.00136]
    lo, hi = _random_intervals(rng, -744.0, 709.0, 120, edges)
    _check(exp, mp.exp, lo, hi, rng, rel=1e-12, abs_=1e-300)
    big = exp(Interval([709.8, 800.0, 1e300], [709.9, 900.0, np.inf]))
    assert np.all(big.hi == np.inf) and np.all(big.lo >= 1.79e308)
    tiny = exp(Interval([-np.inf, -1e5], [-800.0, -900.0]))
    assert np.all(tiny.lo == 0.0) and np.all(tiny.hi <= 5e-324)


def test_log_and_log10_against_mpmath_at_the_domain_edges():
    rng = np.random.default_rng(12)
    lo, hi = _random_intervals(rng, 1e-3, 1e3, 80, [1.0, 5e-324, 1.7976931348623157e308,
                                                      0.7071067811865476, 1.4142135623730951])
    wide_lo, wide_hi = _random_intervals(rng, 0.0, 1.0, 20, [])
    lo = np.concatenate([lo, 10.0 ** (wide_lo * 600 - 300)])
    hi = np.concatenate([hi, 10.0 ** (wide_hi * 600 - 300)])
    _check(log, mp.log, lo, hi, rng, rel=1e-13, abs_=1e-15)
    _check(log10, lambda t: mp.log10(t), lo, hi, rng, rel=1e-13, abs_=1e-15)
    edge = log(Interval([0.0, -2.0, -3.0, 2.0], [1.0, 3.0, -1.0, np.inf]))
    assert edge.lo[0] == -np.inf and edge.hi[0] >= 0.0  # touches 0: a half-line
    assert edge.lo[1] == -np.inf and _mp(edge.hi[1]) >= mp.log(3)
    assert edge.lo[2] == -np.inf and edge.hi[2] == np.inf  # no real log: the whole line
    assert edge.hi[3] == np.inf and _mp(edge.lo[3]) <= mp.log(2)


def test_erfc_against_mpmath_across_its_branches():
    rng = np.random.default_rng(13)
    nodes = [m / 16 + s / 32 for m in range(0, 97, 7) for s in (-1, 1)]
    edges = [0.0, 6.0, -6.0, 5.999999999999999, 27.2, -27.2, 1e-300] + nodes
    lo, hi = _random_intervals(rng, -8.0, 30.0, 150, edges)
    _check(erfc, mp.erfc, lo, hi, rng, rel=1e-12, abs_=2e-15)
    inf = erfc(Interval([-np.inf, 1e10, -np.inf], [-1e10, np.inf, np.inf]))
    assert list(inf.lo) == [pytest.approx(2.0), 0.0, 0.0] and inf.hi[1] <= 5e-324
    assert inf.hi[0] == 2.0 and inf.hi[2] == 2.0


def test_pow_const_is_exp_of_x_log_base():
    rng = np.random.default_rng(14)
    lo, hi = _random_intervals(rng, -30.0, 30.0, 60, [0.0, 1.0])
    _check(lambda iv: pow_const(10.0, iv), lambda t: mp.power(10, t), lo, hi, rng,
           rel=1e-12, abs_=1e-300)


def _values_at(func, point):
    """The three printers' enclosures of one expression at one point."""
    iv = func[0](*[Interval.point(v) for v in point])[0]
    ball = func[1](*[arb(float(v)) for v in point])[0]
    ai = func[2](*[ArbInterval.from_floats(v, v) for v in point])[0]
    return iv, ball, ai


def test_printers_enclose_exp_log_erfc_pi_and_symbolic_powers():
    expr = (sp.erfc(sp.Pow(10, X / 20)) * sp.exp(-X**2 / 50) + sp.log(1 + Y**2, 10)
            + sp.sqrt(sp.pi) * sp.exp(Y / 3) - sp.E * sp.log(2 + X**2))
    funcs = (interval_lambdify([X, Y], [expr]), arb_lambdify([X, Y], [expr]),
             arb_lambdify([X, Y], [expr], arithmetic="interval"))
    assert "_erfc(" in funcs[0].source and "_powc(" in funcs[0].source
    rng = np.random.default_rng(15)
    for x, y in rng.uniform(-20, 20, (40, 2)):
        v = mp.erfc(mp.power(10, _mp(x) / 20)) * mp.exp(-_mp(x) ** 2 / 50) \
            + mp.log10(1 + _mp(y) ** 2) + mp.sqrt(mp.pi) * mp.exp(_mp(y) / 3) \
            - mp.e * mp.log(2 + _mp(x) ** 2)
        iv, ball, ai = _values_at(funcs, (x, y))
        assert _mp(iv.lo) <= v <= _mp(iv.hi)
        assert _in_ball(ball, v) and _in_ai(ai, v)
        assert float(iv.hi - iv.lo) <= 1e-12 * (1 + abs(float(v)))


def test_printers_on_boxes_contain_sampled_points():
    expr = sp.erfc(sp.sqrt(sp.Pow(10, (30 - 20 * sp.log(sp.Max(1, X**2 + Y**2), 10)) / 10)))
    fi, fa = interval_lambdify([X, Y], [expr]), arb_lambdify([X, Y], [expr])
    rng = np.random.default_rng(16)
    for _ in range(30):
        c = rng.uniform(-3, 3, 2)
        w = rng.uniform(0, 0.5, 2)
        iv = fi(Interval(c[0], c[0] + w[0]), Interval(c[1], c[1] + w[1]))[0]
        ball = fa(box_to_arb(c[0], c[0] + w[0]), box_to_arb(c[1], c[1] + w[1]))[0]
        for _ in range(5):
            p = c + rng.uniform(0, 1, 2) * w
            r2 = _mp(p[0]) ** 2 + _mp(p[1]) ** 2
            snr = 30 - 20 * mp.log10(max(mp.mpf(1), r2))
            v = mp.erfc(mp.sqrt(mp.power(10, snr / 10)))
            assert _mp(iv.lo) <= v <= _mp(iv.hi)
            assert _in_ball(ball, v)


def test_log_of_a_box_reaching_zero_is_unknown_in_arb():
    fa = arb_lambdify([X], [sp.log(X)])
    fi = arb_lambdify([X], [sp.log(X)], arithmetic="interval")
    assert fa(box_to_arb(0.0, 1.0))[0].is_nan()
    assert fi(ArbInterval.from_floats(0.0, 1.0))[0].whole
    assert fi(ArbInterval.from_floats(1.0, 2.0))[0].hi >= arb(2).log()


def test_dirac_delta_of_a_kink_is_zero_away_from_it_and_unbounded_on_it():
    # d^2/dx^2 of Max(1, |x|) has DiracDelta terms at the kink |x| = 1
    expr = sp.diff(sp.Max(1, sp.sqrt(X**2 + Y**2)), X, 2)
    assert expr.has(sp.DiracDelta)
    fi = interval_lambdify([X, Y], [expr])
    fa = arb_lambdify([X, Y], [expr])
    fai = arb_lambdify([X, Y], [expr], arithmetic="interval")
    away = fi(Interval(2.0, 2.5), Interval(0.0, 0.1))[0]
    v = mp.diff(lambda t: mp.sqrt(t**2 + mp.mpf("0.05") ** 2), mp.mpf("2.2"), 2)
    assert np.isfinite(away.hi) and _mp(away.lo) <= v <= _mp(away.hi)
    on = fi(Interval(0.9, 1.1), Interval(0.0, 0.1))[0]
    assert on.hi == np.inf  # the second derivative does not exist on the circle |q| = 1
    assert fa(box_to_arb(0.9, 1.1), box_to_arb(0.0, 0.1))[0].is_nan() or not fa(
        box_to_arb(0.9, 1.1), box_to_arb(0.0, 0.1))[0].is_finite()
    assert fai(ArbInterval.from_floats(0.9, 1.1), ArbInterval.from_floats(0.0, 0.1))[0].whole
    assert _in_ball(fa(box_to_arb(2.2, 2.2), box_to_arb(0.05, 0.05))[0], v)
