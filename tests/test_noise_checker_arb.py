"""The checker's arb code for eq 51: half-lines in end-point intervals, exp, pi, DiracDelta, powers.

Every enclosure is compared with the true range sampled at 50 digits (mpmath), and a half-line
must contain every value of the set it bounds.
"""

from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest
import sympy as sp
from flint import arb

from canav_verify.checker.arb_code import arb_code
from canav_verify.checker.arb_endpoints import WHOLE, ArbInterval, as_ai, namespace
from canav_verify.checker.directed import Batch

mp.mp.dps = 50
NS = namespace()
INF = arb("inf")


def _ai(lo, hi):
    return ArbInterval(arb(lo), arb(hi))


def _contains(iv, v) -> bool:
    return iv.whole or (bool(iv.lo <= arb(v)) and bool(arb(v) <= iv.hi))


def test_max_and_min_keep_half_lines_that_a_finite_bound_closes():
    h = NS["_max"](0, WHOLE)  # max(0, anything) >= 0
    assert not h.whole and h.lo == 0 and not h.hi.is_finite()
    c = NS["_min"](_ai(6, 6), h)  # the chord: min(2r, max(0, ...)) is in [0, 2r]
    assert c.lo == 0 and c.hi == 6
    assert NS["_max"](WHOLE, WHOLE).whole


def test_products_of_half_lines_use_0_times_inf_as_0_at_exact_ends():
    h = NS["_sqr"](WHOLE)  # a square is >= 0
    assert h.lo == 0 and not h.hi.is_finite()
    assert (_ai(0, 0) * h).lo == 0 and (_ai(0, 0) * h).hi == 0
    p = _ai(2, 3) * h
    assert p.lo == 0 and not p.hi.is_finite()
    assert (_ai(-1, 3) * h).whole  # both signs: both ends infinite
    assert NS["_sqrt"](h + h).lo == 0  # a norm of unbounded terms is still >= 0
    assert (h - h).whole  # inf - inf


def test_zero_over_a_divisor_touching_zero_is_zero():
    q = _ai(0, 0) / _ai(0, 2)
    assert q.lo == 0 and q.hi == 0
    q = _ai(1, 2) / _ai(0, 2)
    assert q.lo == arb(0.5) and not q.hi.is_finite()


@pytest.mark.parametrize("seed", range(5))
def test_exp_pi_dirac_and_real_powers_contain_the_values(seed):
    rng = np.random.default_rng(seed)
    t = sp.Symbol("t", real=True)
    exprs = [sp.exp(t), sp.pi * t, sp.DiracDelta(t - 3), t ** sp.Rational(193, 50),
             10 ** (t / 20), sp.E * t]
    code = arb_code([t], exprs)
    lo = float(rng.uniform(0.5, 5.0))
    hi = lo + float(rng.uniform(1e-6, 2.0))
    out = code.interval(ArbInterval.from_floats(lo, hi))
    for k, x in enumerate(np.linspace(lo, hi, 7)):
        x = mp.mpf(x)
        vals = [mp.exp(x), mp.pi * x, None, x ** (mp.mpf(193) / 50), mp.mpf(10) ** (x / 20),
                mp.e * x]
        for iv, v in zip(out, vals, strict=True):
            if v is not None:
                assert _contains(iv, mp.nstr(v, 40)), (k, iv, v)
    dirac = out[2]
    assert dirac.whole if lo <= 3 <= hi else (dirac.lo == 0 and dirac.hi == 0)


def test_exp_of_the_whole_line_and_far_below_double_range():
    assert NS["_exp"](WHOLE).whole
    e = NS["_exp"](as_ai(-1000))  # erfc's tail at eq 51's SNRs: arb does not underflow
    assert e.lo > 0 and e.hi < arb("1e-400") and _contains(e, mp.nstr(mp.exp(-1000), 40))


def test_an_exact_zero_factor_or_dividend_gives_zero_even_against_the_whole_line():
    # the engine's rule (0 x = 0 for every real x; 0 / y = 0 for every y != 0): the checker's
    # end-point arithmetic and its directed-rounding pass give 0 too, so such a leaf re-proves
    for q in (_ai(0, 0) * WHOLE, WHOLE * _ai(0, 0), _ai(0, 0) / WHOLE, _ai(0, 0) / _ai(-1, 1)):
        assert not q.whole and q.lo == 0 and q.hi == 0
    assert (_ai(1, 2) * WHOLE).whole and (_ai(1, 2) / _ai(-1, 1)).whole
    inf = np.inf
    for p in (Batch(0.0, 0.0) * Batch(-inf, inf), Batch(-inf, inf) * Batch(0.0, 0.0),
              Batch(0.0, 0.0) / Batch(-inf, inf), Batch(0.0, 0.0) / Batch(-1.0, 1.0)):
        assert float(np.asarray(p.lo).reshape(-1)[0]) == 0.0
        assert float(np.asarray(p.hi).reshape(-1)[0]) == 0.0
    wide = Batch(0.0, 1e-300) * Batch(-inf, inf)  # not exactly zero: whole line
    assert np.asarray(wide.lo).reshape(-1)[0] == -inf
