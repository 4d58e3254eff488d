"""Interval arithmetic with arb end points: the checker's second arithmetic.

The checker's own copy (it shares no code path with the engine, nor with the engine-side
:mod:`canav_verify.intervals`), extended with ``log`` and ``erfc``.

An :class:`ArbInterval` is ``[lo, hi]`` with both ends exact arb numbers (zero radius); every
operation computes its ends with python-flint's correctly rounded arb operations at the working
precision ``flint.ctx.prec`` and keeps the outer end of each result ball (``lower()`` of the lower
end, ``upper()`` of the upper end). So it is outward-rounded interval arithmetic at arbitrary
precision, computed by a different library and a different code path from the engine's float64
``nextafter`` intervals.

Why end points and not balls: a ball stores its radius with 30 bits, so a wide non-negative
range such as ``[0, 4.25]`` becomes ``mid +- rad`` with ``mid - rad`` slightly below 0, and the
product of two wide non-negative balls is not even non-negative. Claims such as
``inf ||grad J|| >= 0`` or ``beta' ||grad J|| >= 0`` on wide leaves could then never be re-proved.
End points keep them exact.

An infinite end makes the result the whole line (conservative); NaN never appears.
"""

from __future__ import annotations

import math
import numbers

from flint import arb

from canav_verify.checker.arb_truth import FALSE, TRUE, ArbTruth

__all__ = ["ArbInterval", "WHOLE", "as_ai", "namespace"]


def _pt(v) -> arb:
    return v if isinstance(v, arb) else arb(v)


class ArbInterval:
    """``[lo, hi]`` with exact arb ends; ``whole`` for the whole line."""

    __slots__ = ("lo", "hi", "whole")

    def __init__(self, lo, hi, whole: bool = False):
        self.whole = whole
        self.lo = None if whole else _pt(lo)
        self.hi = None if whole else _pt(hi)

    # -- construction -------------------------------------------------------------------------
    @classmethod
    def from_floats(cls, lo: float, hi: float) -> ArbInterval:
        """The box side ``[lo, hi]`` (exact doubles); an infinite end gives the whole line."""
        if not (math.isfinite(lo) and math.isfinite(hi)):
            return WHOLE
        return cls(arb(float(lo)), arb(float(hi)))

    @staticmethod
    def _outer(lo_ball: arb, hi_ball: arb) -> ArbInterval:
        lo, hi = lo_ball.lower(), hi_ball.upper()
        if lo.is_finite() and hi.is_finite():
            return ArbInterval(lo, hi)
        # issue 17: a half-line (one finite end, the other an infinity on its side: the
        # engine's [0, inf] of a norm); NaN or two infinite ends: the whole line
        if lo.is_finite() and hi > lo:
            return ArbInterval(lo, _INF)
        if hi.is_finite() and lo < hi:
            return ArbInterval(-_INF, hi)
        return WHOLE

    def union(self, other) -> ArbInterval:
        o = as_ai(other)
        if self.whole or o.whole:
            return WHOLE
        return ArbInterval(self.lo if self.lo <= o.lo else o.lo,
                           self.hi if self.hi >= o.hi else o.hi)

    def intersection(self, other) -> ArbInterval | None:
        o = as_ai(other)
        if self.whole:
            return o
        if o.whole:
            return self
        lo = self.lo if self.lo >= o.lo else o.lo
        hi = self.hi if self.hi <= o.hi else o.hi
        return None if lo > hi else ArbInterval(lo, hi)

    def __repr__(self) -> str:
        return "ArbInterval(whole)" if self.whole else f"ArbInterval({self.lo}, {self.hi})"

    # -- arithmetic ----------------------------------------------------------------------------
    def __neg__(self):
        return WHOLE if self.whole else ArbInterval(-self.hi, -self.lo)

    def __pos__(self):
        return self

    def __add__(self, other):
        o = as_ai(other)
        if self.whole or o.whole:
            return WHOLE
        return self._outer(self.lo + o.lo, self.hi + o.hi)

    __radd__ = __add__

    def __sub__(self, other):
        o = as_ai(other)
        if self.whole or o.whole:
            return WHOLE
        return self._outer(self.lo - o.hi, self.hi - o.lo)

    def __rsub__(self, other):
        return as_ai(other) - self

    def _exact_zero(self) -> bool:
        return not self.whole and self.lo == 0 and self.hi == 0

    def __mul__(self, other):
        o = as_ai(other)
        if self._exact_zero() or o._exact_zero():  # 0 x = 0 for every real x (as the engine)
            return ArbInterval(arb(0), arb(0))
        if self.whole or o.whole:
            return WHOLE
        ps = [_times(self.lo, o.lo), _times(self.lo, o.hi), _times(self.hi, o.lo),
              _times(self.hi, o.hi)]
        if all(p.is_finite() for p in ps):
            lo = min((p.lower() for p in ps), key=_key)
            hi = max((p.upper() for p in ps), key=_key)
            return ArbInterval(lo, hi)
        # issue 17: half-lines (0 * inf = 0 at exact end points, as for the sets they bound)
        los, his = [p.lower() for p in ps], [p.upper() for p in ps]
        if not all(v < _INF or v == _INF for v in los + his):  # a NaN end
            return WHOLE
        lo, hi = los[0], his[0]
        for v in los[1:]:
            lo = v if v < lo else lo
        for v in his[1:]:
            hi = v if v > hi else hi
        return ArbInterval._outer(lo, hi)

    __rmul__ = __mul__

    def __truediv__(self, other):
        o = as_ai(other)
        if self._exact_zero():  # 0 / y = 0 for every y != 0 of the range (as the engine)
            return ArbInterval(arb(0), arb(0))
        if self.whole or o.whole:
            return WHOLE
        if o.lo <= 0 <= o.hi:
            return self._div_touching_zero(o)
        qs = [self.lo / o.lo, self.lo / o.hi, self.hi / o.lo, self.hi / o.hi]
        if not all(q.is_finite() for q in qs):
            return WHOLE
        return ArbInterval(min((q.lower() for q in qs), key=_key),
                           max((q.upper() for q in qs), key=_key))

    def _div_touching_zero(self, o) -> ArbInterval:
        """Division by a divisor whose closed range touches 0 (0 itself is outside the domain).

        As the float engine does: ``[0, bh]`` with a non-negative numerator gives
        ``[lo / bh, +inf]``, with a non-positive one ``[-inf, hi / bh]``; ``[bl, 0]`` mirrors it;
        anything else is the whole line. An infinite end is an arb infinity: every later
        operation but a comparison turns the interval into the whole line (``_outer``).
        """
        inf = arb("inf")
        if self.lo == 0 and self.hi == 0:  # issue 17: 0 / y = 0 for every y != 0 of the range
            return ArbInterval(arb(0), arb(0))
        if o.lo == 0 and o.hi > 0:
            if self.lo >= 0:
                q = self.lo / o.hi
                return WHOLE if not q.is_finite() else ArbInterval(q.lower(), inf)
            if self.hi <= 0:
                q = self.hi / o.hi
                return WHOLE if not q.is_finite() else ArbInterval(-inf, q.upper())
        if o.hi == 0 and o.lo < 0:
            if self.lo >= 0:
                q = self.lo / o.lo
                return WHOLE if not q.is_finite() else ArbInterval(-inf, q.upper())
            if self.hi <= 0:
                q = self.hi / o.lo
                return WHOLE if not q.is_finite() else ArbInterval(q.lower(), inf)
        return WHOLE

    def __rtruediv__(self, other):
        return as_ai(other) / self

    def __abs__(self):
        if self.whole:
            return ArbInterval(arb(0), _INF)  # issue 17: a half-line
        if self.lo >= 0:
            return self
        if self.hi <= 0:
            return -self
        return ArbInterval(arb(0), -self.lo if -self.lo >= self.hi else self.hi)

    # -- comparisons give three-valued truths elsewhere; plain Python ordering is refused ------
    def __bool__(self):
        raise TypeError("an ArbInterval has no truth value")


_INF = arb("inf")


def _times(a: arb, b: arb) -> arb:
    """The product of two exact ends, with ``0 * inf = 0`` (issue 17)."""
    return arb(0) if a == 0 or b == 0 else a * b


def _key(a: arb):
    # exact points: compare through their midpoints (exact; radius 0)
    return a.mid()


WHOLE = ArbInterval(None, None, whole=True)


def as_ai(v) -> ArbInterval:
    """An :class:`ArbInterval` for an interval, an exact arb point or a Python number."""
    if isinstance(v, ArbInterval):
        return v
    if isinstance(v, arb):
        if not v.is_finite():
            return WHOLE
        return ArbInterval(v.lower(), v.upper())
    if isinstance(v, numbers.Integral):
        return ArbInterval(arb(int(v)), arb(int(v)))
    if isinstance(v, numbers.Real):
        f = float(v)
        return WHOLE if not math.isfinite(f) else ArbInterval(arb(f), arb(f))
    raise TypeError(f"cannot make an ArbInterval of {type(v).__name__}")


# -- the generated code's namespace in interval mode (see arb_printer.arb_lambdify) -------------
def _rat(p: int, q: int) -> ArbInterval:
    return as_ai(p) / as_ai(q) if q != 1 else as_ai(p)


def _sqr(x) -> ArbInterval:
    x = as_ai(x)
    if x.whole:
        return ArbInterval(arb(0), _INF)  # issue 17: a half-line
    a = abs(x)
    return ArbInterval._outer(a.lo * a.lo, a.hi * a.hi)


def _sqrt(x) -> ArbInterval:
    x = as_ai(x)
    if x.whole:  # issue 17: the real square root of any value it has is >= 0 (a half-line)
        return ArbInterval(arb(0), _INF)
    if x.hi < 0:
        return WHOLE
    lo = x.lo if x.lo >= 0 else arb(0)
    return ArbInterval(lo.sqrt().lower() if lo > 0 else arb(0), x.hi.sqrt().upper())


def _pow(x, n: int) -> ArbInterval:
    x = as_ai(x)
    if x.whole:
        return WHOLE
    if n % 2 == 0:
        a = abs(x)
        return ArbInterval._outer(a.lo ** n, a.hi ** n)
    return ArbInterval._outer(x.lo ** n, x.hi ** n)


def _ends(a):
    """``(lo, hi)`` with the whole line as ``(-inf, +inf)`` (arb infinities)."""
    return (-arb("inf"), arb("inf")) if a.whole else (a.lo, a.hi)


def _half_line(lo, hi) -> ArbInterval:
    """``[lo, hi]`` with at most one infinite end (issue 17: max(0, whole) = [0, +inf], which a
    later min with a finite bound makes finite again, as in the engine); both: the whole line."""
    if not lo.is_finite() and not hi.is_finite():
        return WHOLE
    return ArbInterval(lo, hi)


def _max(a, b) -> ArbInterval:
    (alo, ahi), (blo, bhi) = _ends(as_ai(a)), _ends(as_ai(b))
    return _half_line(alo if alo >= blo else blo, ahi if ahi >= bhi else bhi)


def _min(a, b) -> ArbInterval:
    (alo, ahi), (blo, bhi) = _ends(as_ai(a)), _ends(as_ai(b))
    return _half_line(alo if alo <= blo else blo, ahi if ahi <= bhi else bhi)


def _heaviside(x, h0) -> ArbInterval:
    x = as_ai(x)
    if not x.whole and x.lo > 0:
        return as_ai(1)
    if not x.whole and x.hi < 0:
        return as_ai(0)
    return as_ai(0).union(as_ai(1)).union(as_ai(h0))


def _sign(x) -> ArbInterval:
    x = as_ai(x)
    if x.whole:
        return _UNIT
    lo = -1 if x.lo < 0 else (0 if x.lo == 0 else 1)
    hi = 1 if x.hi > 0 else (0 if x.hi == 0 else -1)
    return ArbInterval(arb(lo), arb(hi))


def _piecewise(*pairs) -> ArbInterval:
    result = None
    for value, cond in pairs:
        if cond.no:
            continue
        v = as_ai(value)
        result = v if result is None else result.union(v)
        if cond.yes:
            break
    return WHOLE if result is None else result


_UNIT = ArbInterval(arb(-1), arb(1))


def _unit(component, ax, ay) -> ArbInterval:
    c = as_ai(component)
    if not c.whole and c.lo >= 0 and c.hi <= 0:
        return ArbInterval(arb(0), arb(0))  # 0 on the box (and 0 at the origin)
    natural = c / _sqrt(_sqr(ax) + _sqr(ay))
    if natural.whole:  # the box touches the origin: the component's sign still bounds it
        if c.whole:
            return _UNIT
        if c.lo >= 0:
            return ArbInterval(arb(0), arb(1))
        if c.hi <= 0:
            return ArbInterval(arb(-1), arb(0))
        return _UNIT
    out = natural.intersection(_UNIT)
    return _UNIT if out is None else out


def _unit_x(ax, ay):
    return _unit(ax, ax, ay)


def _unit_y(ax, ay):
    return _unit(ay, ax, ay)


def _truth(yes: bool, no: bool):
    return ArbTruth(yes, no)


def _log(x) -> ArbInterval:
    """Increasing on ``(0, inf)``; the whole line unless the interval is positive."""
    x = as_ai(x)
    if x.whole or not x.lo > 0:
        return WHOLE
    return ArbInterval._outer(x.lo.log(), x.hi.log())


def _erfc(x) -> ArbInterval:
    """Decreasing everywhere: ``[erfc(hi), erfc(lo)]``."""
    x = as_ai(x)
    if x.whole:
        return ArbInterval(arb(0), arb(2))
    return ArbInterval._outer(x.hi.erfc(), x.lo.erfc())


def _exp(x) -> ArbInterval:
    """Increasing (issue 17, eq 51); the whole line on the whole line."""
    x = as_ai(x)
    if x.whole:
        return WHOLE
    return ArbInterval._outer(x.lo.exp(), x.hi.exp())


def _dirac(x, k: int = 0) -> ArbInterval:
    """``DiracDelta(x, k)`` (issue 17): ``[0, 0]`` where ``x`` is certainly not 0, else the
    whole line (the derivative of a kink: no finite value)."""
    x = as_ai(x)
    if not x.whole and (x.lo > 0 or x.hi < 0):
        return ArbInterval(arb(0), arb(0))
    return WHOLE


def _pi() -> ArbInterval:  # issue 17
    p = arb.pi()
    return ArbInterval(p.lower(), p.upper())


def _lt(a, b):
    a, b = as_ai(a), as_ai(b)
    if a.whole or b.whole:
        return _truth(False, False)
    return _truth(bool(a.hi < b.lo), bool(a.lo >= b.hi))


def _le(a, b):
    a, b = as_ai(a), as_ai(b)
    if a.whole or b.whole:
        return _truth(False, False)
    return _truth(bool(a.hi <= b.lo), bool(a.lo > b.hi))


def _gt(a, b):
    return _lt(b, a)


def _ge(a, b):
    return _le(b, a)


def _eq(a, b):
    a, b = as_ai(a), as_ai(b)
    if a.whole or b.whole:
        return _truth(False, False)
    point = bool(a.lo == a.hi == b.lo == b.hi)
    return _truth(point, bool(a.hi < b.lo or b.hi < a.lo))


def _ne(a, b):
    return ~_eq(a, b)


def namespace() -> dict:
    """The runtime names of generated code in interval mode (:mod:`.arb_code`)."""
    return {
        "_log": _log, "_erfc": _erfc, "_exp": _exp, "_dirac": _dirac, "_pi": _pi,  # issue 17
        "_arb": as_ai, "_rat": _rat, "_sqr": _sqr, "_sqrt": _sqrt, "_pow": _pow, "_max": _max,
        "_min": _min, "_heaviside": _heaviside, "_sign": _sign, "_piecewise": _piecewise,
        "_unit_x": _unit_x, "_unit_y": _unit_y, "_lt": _lt, "_le": _le, "_gt": _gt, "_ge": _ge,
        "_eq": _eq, "_ne": _ne, "_TRUE": TRUE, "_FALSE": FALSE,
    }
