"""The checker's own arb printer (a SymPy CodePrinter): enclosures contain the true values."""

from __future__ import annotations

import math

import mpmath
import pytest
import sympy as sp
from flint import arb
from hypothesis import given, settings
from hypothesis import strategies as st

from canav_verify.checker.arb_code import ArbCodePrinter, arb_code
from canav_verify.checker.arb_endpoints import ArbInterval
from canav_verify.symbolic.functions import UnitX

x, y = sp.symbols("x y")
EXPRS = [sp.sqrt(x**2 + y**2) - sp.Rational(1, 3) * x, sp.log(1 + x**2) * sp.erfc(y),
         sp.Max(x, y) ** 3 / (1 + y**2), sp.Abs(x - y) + sp.Float(0.1) * x,
         UnitX(x, y + 5), sp.log(2 + x, 10)]
F = sp.lambdify((x, y), [e.replace(UnitX, lambda a, b: a / sp.sqrt(a**2 + b**2))
                         for e in EXPRS], modules=["mpmath"])
CODE = arb_code((x, y), EXPRS)


def test_it_is_a_sympy_code_printer():
    assert isinstance(ArbCodePrinter({x: "x"}), sp.printing.codeprinter.CodePrinter)


@settings(max_examples=40, deadline=None)
@given(a=st.floats(-1.5, 3), b=st.floats(-3, 3), w=st.floats(0, 0.5))
def test_ball_and_interval_enclosures_contain_the_values(a, b, w):
    with mpmath.workdps(60):  # the reference, to 60 digits, as a ball 1e-50 wide (relative)
        true = [arb(mpmath.nstr(v, 60)) * arb(1, 1e-50) for v in F(mpmath.mpf(a), mpmath.mpf(b))]
    balls = CODE.ball(arb(a), arb(b))
    box = CODE.interval(ArbInterval.from_floats(a, a + w), ArbInterval.from_floats(b, b + w))
    for t, ball, iv in zip(true, balls, box, strict=True):
        assert ball.is_finite() and ball.overlaps(t)
        assert iv.whole or bool(iv.lo <= t.upper()) and bool(t.lower() <= iv.hi)


def test_intervals_keep_a_wide_nonnegative_range_nonnegative():
    c = arb_code((x,), [x**2 * (x + 1) ** 2])
    v = c.interval(ArbInterval.from_floats(0.0, 4.25))[0]
    assert bool(v.lo >= 0)


def test_log_of_a_range_reaching_zero_is_unknown_not_wrong():
    c = arb_code((x,), [sp.log(x)])
    assert c.interval(ArbInterval.from_floats(0.0, 1.0))[0].whole
    assert not c.ball(arb(0).union(arb(1)))[0].is_finite()
    assert math.isclose(float(c.ball(arb(math.e))[0].mid()), 1.0)


def test_conditions_are_three_valued_and_unknown_nodes_are_refused():
    t = arb_code((x, y), [sp.And(x < y, sp.Or(x > 0, sp.Not(y <= 1)))])
    assert t.ball(arb(1), arb(2))[0].yes
    assert t.ball(arb(-1), arb(0))[0].no
    assert t.interval(ArbInterval.from_floats(0, 3), ArbInterval.from_floats(1, 2))[0].unknown
    with pytest.raises(NotImplementedError, match="gamma"):
        arb_code((x,), [sp.gamma(x)])
