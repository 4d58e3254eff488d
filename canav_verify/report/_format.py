"""Number formatting for the report: sound sides are rounded outward, never toward the value.

A bracket ``[lower, upper]`` printed with 4 significant digits shows ``lower`` rounded down and
``upper`` rounded up, so the printed interval still encloses the true value (the certificate keeps
the exact doubles). Point values (gains, coordinates) use ``%.4g``.
"""

from __future__ import annotations

import math
from decimal import ROUND_CEILING, ROUND_FLOOR, Decimal

from canav_verify.bounds.bracket import float_from_json

__all__ = ["to_float", "fmt_point", "fmt_down", "fmt_up", "fmt_bracket", "fmt_member",
           "clamp_nonnegative", "fmt_gap",
           "relative_gap", "fmt_seconds", "fmt_xy"]

INF, NEG_INF = "inf", "-inf"


def to_float(v) -> float:
    """A certificate number (float or ``"inf"``/``"-inf"``) as a float."""
    return float_from_json(v)


def _special(v: float) -> str | None:
    if math.isnan(v):
        return "nan"
    if math.isinf(v):
        return INF if v > 0 else NEG_INF
    if v == 0.0:
        return "0"
    return None


def _render(d: Decimal, sig: int) -> str:
    """A decimal with at most ``sig`` significant digits, without further rounding."""
    a = abs(d)
    if Decimal("0.001") <= a < Decimal("100000"):
        s = format(d, "f")
        if "." in s:
            s = s.rstrip("0").rstrip(".")
        return s
    s = format(d, f".{sig - 1}e")  # exact: d already has <= sig significant digits
    mant, exp = s.split("e")
    if "." in mant:
        mant = mant.rstrip("0").rstrip(".")
    return f"{mant}e{int(exp):+d}"


TINY = 2.2250738585072014e-308  # the smallest normal double


def _directed(v: float, sig: int, rounding: str) -> str:
    sp = _special(v)
    if sp is not None:
        return sp
    if abs(v) < TINY:  # a subnormal is printed as the nearest normal number outward
        v = (TINY if v > 0 else 0.0) if rounding == ROUND_CEILING else (-TINY if v < 0 else 0.0)
        if v == 0.0:
            return "0"
    d = Decimal(v)  # exact value of the double
    q = Decimal(1).scaleb(d.adjusted() - (sig - 1))
    return _render(d.quantize(q, rounding=rounding), sig)


def fmt_down(v, sig: int = 4) -> str:
    """``v`` rounded toward ``-inf`` to ``sig`` significant digits (a printed lower side)."""
    return _directed(to_float(v), sig, ROUND_FLOOR)


def fmt_up(v, sig: int = 4) -> str:
    """``v`` rounded toward ``+inf`` to ``sig`` significant digits (a printed upper side)."""
    return _directed(to_float(v), sig, ROUND_CEILING)


def fmt_point(v, sig: int = 4) -> str:
    """A point value (a gain, a coordinate) to ``sig`` significant digits."""
    if v is None:
        return "—"
    v = to_float(v)
    sp = _special(v)
    if sp is not None:
        return sp
    s = f"{v:.{sig}g}"
    if "e" in s:
        mant, exp = s.split("e")
        s = f"{mant}e{int(exp):+d}"
    return s


def fmt_bracket(lo, hi, sig: int = 4) -> str:
    """``[lower, upper]`` rounded outward; a bracket whose two sides are the same infinity is
    a proved value, printed ``+∞ (proved)`` or ``−∞ (proved)``."""
    lo, hi = to_float(lo), to_float(hi)
    if lo == hi and math.isinf(lo):
        return f"{'+' if lo > 0 else '−'}∞ (proved)"
    return f"[{fmt_down(lo, sig)}, {fmt_up(hi, sig)}]"


def fmt_member(label: str, lo, hi, sig: int = 4) -> str:
    """``label ∈ [lower, upper]``, or ``label = +∞ (proved)`` when both sides are that
    infinity."""
    lo, hi = to_float(lo), to_float(hi)
    if lo == hi and math.isinf(lo):
        return f"{label} = {fmt_bracket(lo, hi, sig)}"
    return f"{label} ∈ {fmt_bracket(lo, hi, sig)}"


def clamp_nonnegative(lo, hi) -> tuple[float, float, bool]:
    """``(max(lo, 0), max(hi, 0), clamped)`` for a quantity that is never negative (a norm, a
    sum of squares): a negative side is outward rounding, and 0 is the proved bound."""
    lo, hi = to_float(lo), to_float(hi)
    return max(lo, 0.0), max(hi, 0.0), lo < 0.0 or hi < 0.0


def relative_gap(lo, hi) -> float:
    """``(upper - lower) / max(|lower|, |upper|)`` (the engine's stopping measure); 0 for a
    point, ``inf`` when a side is infinite."""
    lo, hi = to_float(lo), to_float(hi)
    if lo == hi:
        return 0.0
    if math.isinf(lo) or math.isinf(hi):
        return math.inf
    return (hi - lo) / max(abs(lo), abs(hi), 1e-300)


def fmt_gap(lo, hi) -> str:
    """The relative gap as a short text (``"inf"`` when a side is infinite)."""
    g = relative_gap(lo, hi)
    if g == 0.0:
        return "0"
    if math.isinf(g):
        return INF
    return f"{g:.2g}"


def fmt_seconds(s) -> str:
    """Seconds with 2 significant digits below 10 s."""
    s = float(s)
    return f"{s:.2g} s" if s < 10 else f"{s:.0f} s"


def fmt_xy(p) -> str:
    """A point ``(x, y)``."""
    return f"({fmt_point(p[0])}, {fmt_point(p[1])})"
