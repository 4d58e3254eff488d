"""The second-order Taylor bound and the monotonicity test (bounds.taylor, bounds.monotone)."""

from __future__ import annotations

from types import SimpleNamespace

import mpmath
import numpy as np
import pytest
import sympy as sp

from canav_verify.bounds.engine import bound_inf, bound_sup
from canav_verify.bounds.monotone import MonotoneTest
from canav_verify.bounds.region import Region
from canav_verify.bounds.taylor import SecondOrder, domain_terms, log_parts
from canav_verify.certificates import certify as certify_module
from canav_verify.errors import ArgumentError

a, b = sp.symbols("a b")


def small_world(seed: int):
    """A random 2-D world: a disc, an obstacle, a clamped product with a norm (eq 49's shape)."""
    rng = np.random.default_rng(seed)
    R = float(rng.uniform(4, 8))
    o = rng.uniform(-R / 2, R / 2, 2)
    r = float(rng.uniform(0.5, 1.5))
    t = rng.uniform(-R, R, 2)
    Rq, (o1, o2), rq = sp.Rational(R), (sp.Rational(o[0]), sp.Rational(o[1])), sp.Rational(r)
    wall = Rq**2 - a**2 - b**2
    obst = (a - o1)**2 + (b - o2)**2 - rq**2
    norm = sp.sqrt((a - sp.Rational(t[0]))**2 + (b - sp.Rational(t[1]))**2 + 1)
    f = sp.Max(1, wall) * sp.Max(1, obst) * norm
    region = Region((a, b), ([-R - 1, -R - 1], [R + 1, R + 1]), sp.And(wall >= 1, obst >= 1))
    return f, region


def _values(f, pts):
    F = sp.lambdify((a, b), f, "mpmath")
    with mpmath.workdps(50):
        return [F(mpmath.mpf(float(p[0])), mpmath.mpf(float(p[1]))) for p in pts]


def test_log_parts_replaces_the_clamps_the_region_implies():
    f, region = small_world(0)
    parts = log_parts(f, region.constraint)
    assert not any(isinstance(h, sp.Max) for h in parts.form.atoms(sp.Function))
    assert len(parts.factors) == 3
    # without the obstacle conjunct its clamp is no longer implied: refused
    with pytest.raises(ArgumentError, match="clamp"):
        log_parts(f, region.constraint.args[0])
    with pytest.raises(ArgumentError, match="factors"):
        log_parts(sp.Abs(a) * sp.Max(1, a), a >= 1)


def test_domain_terms_and_a_non_smooth_head():
    assert set(domain_terms(sp.log(a) + sp.sqrt(b))) == {a, b}
    with pytest.raises(ArgumentError, match="non-smooth"):
        domain_terms(sp.log(sp.Abs(a) + 1))


@pytest.mark.parametrize("seed", range(4))
def test_taylor_upper_end_is_above_log_f_at_50_digits(seed):
    f, region = small_world(seed)
    so = SecondOrder(log_parts(f, region.constraint), region.symbols, region.lo, region.hi)
    rng = np.random.default_rng(seed)
    c = rng.uniform(region.lo, region.hi, (40, 2))
    w = rng.choice([1e-3, 0.1, 1.0], size=(40, 1))
    lo, hi = c - w / 2, c + w / 2
    up, glo, ghi, _ = so.evaluate(lo, hi)
    feasible = region.feasible
    checked = 0
    for i in range(40):
        pts = rng.uniform(lo[i], hi[i], (20, 2))
        pts = pts[feasible(pts)]
        for v in _values(f, pts):
            assert mpmath.log(v) <= up[i]  # up is +inf where the domain test fails
            checked += 1
    assert checked > 100 and np.isfinite(up).sum() > 10


def test_monotone_drops_a_box_with_no_maximiser_only():
    x = sp.Symbol("x")
    region = Region((x,), ([0.0], [4.0]), sp.And(x >= 1, x <= 3))
    so = SecondOrder(log_parts(sp.Max(1, x), region.constraint), region.symbols,
                     region.lo, region.hi)
    mono = MonotoneTest(region)
    lo = np.array([[1.5], [2.5], [3.5], [1.0]])
    hi = np.array([[2.0], [3.0], [4.0], [1.2]])
    _, glo, ghi, plus = so.evaluate(lo, hi)
    # [1.5, 2]: log x rises to the right, x <= 3 holds beyond it; [2.5, 3] holds the maximiser
    # (its widened box crosses x = 3); [3.5, 4]: its exit face is the root box's; [1, 1.2]: its
    # widened box crosses x = 1
    assert list(mono.drops(lo, hi, glo, ghi, plus)) == [True, False, False, False]


def test_a_sup_with_taylor_is_sound_and_tighter_at_equal_boxes():
    f, region = small_world(5)
    plain = bound_sup(f, region, max_boxes=400, gap=1e-9, split="absolute", contract=True)
    tay = bound_sup(f, region, max_boxes=400, gap=1e-9, split="absolute", contract=True,
                    taylor=True)
    assert tay.upper <= plain.upper
    rng = np.random.default_rng(5)
    pts = rng.uniform(region.lo, region.hi, (4000, 2))
    pts = pts[region.feasible(pts)]
    assert max(_values(f, pts)) <= tay.upper
    assert tay.lower <= tay.upper


def test_taylor_is_refused_for_an_inf_and_a_bad_shape():
    f, region = small_world(0)
    with pytest.raises(ArgumentError, match="taylor"):
        bound_inf(f, region, max_boxes=10, taylor=True)
    with pytest.raises(ArgumentError, match="taylor"):
        bound_sup(a + b, region, max_boxes=10, taylor=True)
    with pytest.raises(ArgumentError, match="taylor"):
        bound_sup(f, region, max_boxes=10, taylor=1)


def test_certify_keeps_taylor_only_where_it_fits():
    f, region = small_world(0)
    spec = SimpleNamespace(kind="sup", region=region)
    assert certify_module._taylor_fits(f, spec)
    assert not certify_module._taylor_fits(f, SimpleNamespace(kind="inf", region=region))
    assert not certify_module._taylor_fits(sp.Abs(a) * f, spec)  # one robot's Abs form
    noisy = region.with_constraint(sp.erfc(a) <= 2)  # eq 51's erfc: outside the fast arithmetic
    assert not certify_module._taylor_fits(f, SimpleNamespace(kind="sup", region=noisy))
