"""Printed numbers of the report: sound sides rounded outward, never toward the value."""

from __future__ import annotations

import math
from decimal import Decimal

from hypothesis import given
from hypothesis import strategies as st

from canav_verify.report._format import (
    fmt_bracket,
    fmt_down,
    fmt_gap,
    fmt_member,
    fmt_point,
    fmt_up,
    relative_gap,
)

TINY = 2.2250738585072014e-308

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)


@given(finite)
def test_printed_lower_side_is_at_most_the_value_and_upper_at_least(v):
    lo, hi = Decimal(fmt_down(v)), Decimal(fmt_up(v))
    assert lo <= Decimal(v) <= hi
    if abs(v) >= TINY:
        assert abs(hi - lo) <= abs(Decimal(v)) * Decimal("0.0021")  # 4 significant digits
    else:  # a subnormal: printed as 0 or the smallest normal number, outward
        assert {abs(lo), abs(hi)} <= {Decimal(0), Decimal("2.226e-308")}


@given(finite, finite)
def test_printed_bracket_encloses_both_sides(a, b):
    lo, hi = min(a, b), max(a, b)
    text = fmt_bracket(lo, hi)
    assert text.startswith("[") and text.endswith("]")
    plo, phi = (Decimal(s) for s in text[1:-1].split(", "))
    assert plo <= Decimal(lo) and Decimal(hi) <= phi


def test_known_values():
    assert fmt_down(122.66666666644252) == "122.6"
    assert fmt_up(122.66666666644252) == "122.7"
    assert fmt_up(9999.5) == "10000"
    assert fmt_down(-3.2) == "-3.201"  # the double below -3.2 rounds further down
    assert fmt_up(1.5724785278168823e-06) == "1.573e-6"
    assert fmt_bracket(0.0, "inf") == "[0, inf]"
    assert fmt_bracket("-inf", "-inf") == "−∞ (proved)"  # both sides: a proved value
    assert fmt_bracket("inf", "inf") == "+∞ (proved)"
    assert fmt_member("T", "inf", "inf") == "T = +∞ (proved)"
    assert fmt_member("T", 1.0, "inf") == "T ∈ [1, inf]"
    assert fmt_down(-5e-324) == "-2.226e-308" and fmt_up(-5e-324) == "0"  # subnormals outward
    assert fmt_up(5e-324) == "2.226e-308" and fmt_down(5e-324) == "0"
    assert fmt_point(None) == "—"
    assert fmt_point(6.0) == "6"


def test_relative_gap():
    assert relative_gap(1.0, 2.0) == 0.5
    assert relative_gap(3.0, 3.0) == 0.0
    assert math.isinf(relative_gap(0.0, "inf"))
    assert fmt_gap(0.0, "inf") == "inf"
    assert fmt_gap(-2.0, -1.0) == "0.5"
