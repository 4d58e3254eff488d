"""The zero-factor rule: ``[0, 0] * X = [0, 0]`` and ``[0, 0] / Y = [0, 0]`` (issue 21).

The rule is sound because an enclosure is a closed set of reals (an infinite end bounds the
reals, it is never a value): ``0 x = 0`` for every real ``x`` and ``0 / y = 0`` for every real
``y != 0``. Checked against 50-digit values on random boxes, on a removable singularity of the
``Heaviside(r - 1) q / r`` kind, and on eq 51's ``grad_q J`` at the base station.
"""

from __future__ import annotations

import sys
from pathlib import Path

import mpmath as mp
import numpy as np
import pytest
import sympy as sp

from canav_verify.intervals import Interval, interval_lambdify, raw

sys.path.insert(0, str(Path(__file__).parent))
from test_intervals_arith import random_boxes, random_points  # noqa: E402

mp.mp.dps = 50
X, Y = sp.symbols("X Y", real=True)


def _zeroed(rng, box: Interval, share: float = 0.3) -> Interval:
    """``box`` with a share of its elements replaced by the exact zero ``[0, 0]``."""
    z = rng.uniform(0.0, 1.0, box.shape) < share
    return Interval(np.where(z, 0.0, box.lo), np.where(z, 0.0, box.hi))


def _inside(result: Interval, exact) -> np.ndarray:
    lo = [mp.mpf(float(v)) for v in result.lo]
    hi = [mp.mpf(float(v)) for v in result.hi]
    return np.array([a <= e <= b for a, e, b in zip(lo, exact, hi, strict=True)])


def test_a_product_with_an_exact_zero_factor_is_zero_even_with_an_unbounded_factor():
    zero = Interval(np.zeros(4), np.zeros(4))
    other = Interval(np.array([-np.inf, 1.0, -np.inf, -3.0]), np.array([np.inf, np.inf, -2.0, 5.0]))
    for p in (zero * other, other * zero, zero / other):
        assert np.all(p.lo == 0.0) and np.all(p.hi == 0.0)
    with np.errstate(all="ignore"):  # raw's callers run inside one
        lo, hi = raw.mul(zero.lo, zero.hi, other.lo, other.hi)
    assert np.all(lo == 0.0) and np.all(hi == 0.0)
    # a factor that only contains 0 keeps the whole line against an unbounded one
    near = Interval(np.full(4, -1e-300), np.zeros(4))
    assert (near * other).lo[1] == -np.inf and (near * other).hi[0] == np.inf


def test_products_and_quotients_with_zero_factors_enclose_50_digit_values():
    rng = np.random.default_rng(21)
    n = 3000
    a = _zeroed(rng, random_boxes(rng, n))
    b = _zeroed(rng, random_boxes(rng, n), share=0.1)
    pa, pb = random_points(rng, a), random_points(rng, b)
    ok = np.isfinite(pa) & np.isfinite(pb)
    prod, quot = a * b, a / b
    with np.errstate(all="ignore"):  # raw's callers run inside one
        lo_raw, hi_raw = raw.mul(a.lo, a.hi, b.lo, b.hi)
    assert np.array_equal(lo_raw, prod.lo) and np.array_equal(hi_raw, prod.hi)
    idx = np.flatnonzero(ok)
    exact_p = [mp.mpf(float(pa[i])) * mp.mpf(float(pb[i])) for i in idx]
    assert _inside(Interval(prod.lo[idx], prod.hi[idx]), exact_p).all()
    qi = idx[pb[idx] != 0.0]  # 0 is outside the divisor's domain
    exact_q = [mp.mpf(float(pa[i])) / mp.mpf(float(pb[i])) for i in qi]
    assert _inside(Interval(quot.lo[qi], quot.hi[qi]), exact_q).all()
    za = (a.lo == 0.0) & (a.hi == 0.0)
    assert np.all(prod.lo[za] == 0.0) and np.all(quot.hi[za] == 0.0)


def test_a_removable_heaviside_singularity_is_finite_on_boxes_touching_it():
    """``Heaviside(r - 1) x / r`` is 0 on ``r < 1``: finite at ``r = 0`` and enclosing the
    50-digit values on random boxes, some of them around the singular point."""
    r = sp.sqrt(X**2 + Y**2)
    f = interval_lambdify([X, Y], [sp.Heaviside(r - 1) * X / r + X * Y])
    rng = np.random.default_rng(5)
    c = np.concatenate([rng.uniform(-3, 3, (60, 2)), rng.uniform(-0.3, 0.3, (20, 2))])
    w = rng.uniform(0.0, 0.8, (80, 2))
    out = f(Interval(c[:, 0] - w[:, 0], c[:, 0] + w[:, 0]),
            Interval(c[:, 1] - w[:, 1], c[:, 1] + w[:, 1]))[0]
    at_zero = np.all(np.abs(c) < w, axis=1) & (np.hypot(np.abs(c[:, 0]) + w[:, 0],
                                                       np.abs(c[:, 1]) + w[:, 1]) < 1.0)
    assert at_zero.any() and np.all(np.isfinite(out.lo[at_zero]) & np.isfinite(out.hi[at_zero]))
    for i in range(c.shape[0]):
        for u in rng.uniform(-1.0, 1.0, (4, 2)):
            x, y = (mp.mpf(float(v)) for v in c[i] + u * w[i])
            rr = mp.sqrt(x * x + y * y)
            exact = (x / rr if rr > 1 else 0) + x * y
            assert mp.mpf(float(out.lo[i])) <= exact <= mp.mpf(float(out.hi[i])), (i, exact)


@pytest.fixture(scope="module")
def eq51():
    from test_noise_certify import _small

    from canav_verify.pipeline import prepare

    p = prepare(_small(obstacle=False))
    return p, p.model


def test_eq51_grad_J_is_finite_on_a_box_around_the_base_station(eq51):
    """The base station's removable ``Heaviside(r - 1) q / r`` at ``r = 0`` no longer makes
    eq 51's grad_q J the whole line there; the enclosure holds its 50-digit values."""
    p, m = eq51
    syms = [*m.q, *m.x]
    bs = p.to_centred(np.array([50.0, 50.0]))
    x = p.to_centred(np.array([70.0, 50.0]))
    c = np.array([bs[0], bs[1], x[0], x[1]])
    h = np.array([0.1, 0.1, 1e-3, 1e-3])
    G = [sp.sympify(g) for g in m.grad_q_J]
    out = interval_lambdify(syms, G)(*[Interval(c[j] - h[j], c[j] + h[j]) for j in range(4)])
    assert all(np.isfinite(o.lo) and np.isfinite(o.hi) for o in out)
    rng = np.random.default_rng(3)
    for u in rng.uniform(-1.0, 1.0, (3, 4)):
        pt = {s: sp.Float(repr(float(v)), 60) for s, v in zip(syms, c + u * h, strict=True)}
        for g, o in zip(G, out, strict=True):
            v = mp.mpf(str(sp.N(g.subs(pt), 50)))
            assert mp.mpf(float(o.lo)) <= v <= mp.mpf(float(o.hi))
