"""Vectorised intervals with directed rounding: the checker's fast arithmetic.

A :class:`Batch` is ``[lo, hi]`` over a batch of leaves (numpy float64 arrays, broadcast). Each
lower end is computed with the FPU rounding toward -inf and each upper end toward +inf
(:func:`canav_verify.checker.fpu_mode.rounding`, set per operation batch and restored), so every
result encloses the exact one. Only ``+``, ``-``, ``*``, ``/``, ``sqrt``, integer powers (by
repeated products) and the exact operations ``neg``, ``abs``, ``min``, ``max``, union and
intersection are used: nothing from libm, whose functions are not guaranteed to honour the
mode. NaN never survives an operation: such an end makes the whole line ``[-inf, inf]``, which
proves nothing. A division by an interval containing 0 gives the whole line, or a half-line
when 0 is one end of the divisor and the numerator has one sign (0 is outside the domain).

Anything else (``log``, ``erfc``, ...) raises :class:`Unsupported`; the checker then uses arb.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from canav_verify.checker import fpu_mode
from canav_verify.checker.fpu_mode import DOWN, UP

__all__ = ["Batch", "Truth", "Unsupported", "const", "from_floats", "rat"]

_INF = math.inf


class Unsupported(NotImplementedError):
    """An operation outside the fast arithmetic (the caller falls back to arb)."""


class _Mode:
    """Set the rounding mode on entry and restore the previous one on exit (no generator)."""

    __slots__ = ("mode", "old")

    def __init__(self, mode):
        self.mode, self.old = mode, []

    def __enter__(self):
        self.old.append(fpu_mode._LIB.fegetround())  # a stack: nesting restores each level
        fpu_mode._LIB.fesetround(self.mode)
        return self

    def __exit__(self, *exc):
        fpu_mode._LIB.fesetround(self.old.pop())
        return False


_D, _U = _Mode(DOWN), _Mode(UP)


def _err():
    """numpy stays silent on overflow and invalid operations (NaN ends are cleaned)."""
    return np.errstate(all="ignore")


def _clean(lo, hi):
    """NaN ends (0 * inf, inf - inf) give the whole line."""
    bad = np.isnan(lo) | np.isnan(hi)
    if np.any(bad):
        lo = np.where(bad, -_INF, lo)
        hi = np.where(bad, _INF, hi)
    return lo, hi


def _enclose(x: Fraction) -> tuple[float, float]:
    """The two doubles around an exact rational (both equal when it is a double)."""
    try:
        f = float(x)  # correctly rounded, then checked exactly
    except OverflowError:
        big = float(np.finfo(np.float64).max)
        return (big, _INF) if x > 0 else (-_INF, -big)
    lo = hi = f
    while Fraction(lo) > x:
        lo = math.nextafter(lo, -_INF)
    while Fraction(hi) < x:
        hi = math.nextafter(hi, _INF)
    return lo, hi


def _point(lo: float, hi: float) -> Batch:
    return Batch(np.float64(lo), np.float64(hi))  # numpy scalars: x / 0 is inf, not an error


def rat(p: int, q: int) -> Batch:
    """The rational ``p / q``, enclosed exactly."""
    return _point(*_enclose(Fraction(p, q)))


def const(v) -> Batch:
    """A number or a :class:`Batch` as a :class:`Batch` (ints exactly, floats as they are,
    numpy arrays of floats as point intervals)."""
    if isinstance(v, Batch):
        return v
    if isinstance(v, bool | np.bool_):
        v = int(v)
    if isinstance(v, int | np.integer):
        return _point(*_enclose(Fraction(int(v))))
    if isinstance(v, float | np.floating):
        return _point(float(v), float(v))
    if isinstance(v, np.ndarray) and v.dtype.kind == "f":
        return Batch(v, v)
    raise Unsupported(f"not a number of the fast arithmetic: {type(v).__name__}")


def from_floats(lo, hi) -> Batch:
    """The boxes ``[lo, hi]`` (arrays of doubles, exact)."""
    return Batch(np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64))


class Batch:
    """Intervals ``[lo, hi]`` over a batch (arrays or scalars, broadcast together)."""

    __slots__ = ("lo", "hi")
    __array_priority__ = 1000  # ndarray op Batch -> Batch's reflected operator

    def __init__(self, lo, hi):
        self.lo, self.hi = lo, hi

    def __repr__(self):
        return f"Batch({self.lo!r}, {self.hi!r})"

    # -- exact operations -------------------------------------------------------------------
    def __neg__(self):
        return Batch(-self.hi, -self.lo)

    def __pos__(self):
        return self

    def __abs__(self):
        lo, hi = self.lo, self.hi
        alo = np.where(lo >= 0, lo, np.where(hi <= 0, -hi, 0.0))
        return Batch(alo, np.maximum(-lo, hi))

    def union(self, other):
        o = const(other)
        return Batch(np.minimum(self.lo, o.lo), np.maximum(self.hi, o.hi))

    def max(self, other):
        o = const(other)
        return Batch(np.maximum(self.lo, o.lo), np.maximum(self.hi, o.hi))

    def min(self, other):
        o = const(other)
        return Batch(np.minimum(self.lo, o.lo), np.minimum(self.hi, o.hi))

    # -- rounded operations -----------------------------------------------------------------
    def __add__(self, other):
        o = const(other)
        with _err():
            with _D:
                lo = self.lo + o.lo
            with _U:
                hi = self.hi + o.hi
        return Batch(*_clean(lo, hi))

    __radd__ = __add__

    def __sub__(self, other):
        o = const(other)
        with _err():
            with _D:
                lo = self.lo - o.hi
            with _U:
                hi = self.hi - o.lo
        return Batch(*_clean(lo, hi))

    def __rsub__(self, other):
        return const(other) - self

    def __mul__(self, other):
        o = const(other)
        a, b, c, d = self.lo, self.hi, o.lo, o.hi
        with _err():
            with _D:
                lo = np.minimum(np.minimum(a * c, a * d), np.minimum(b * c, b * d))
            with _U:
                hi = np.maximum(np.maximum(a * c, a * d), np.maximum(b * c, b * d))
        zero = ((a == 0) & (b == 0)) | ((c == 0) & (d == 0))  # 0 x = 0 for every real x
        lo, hi = np.where(zero, 0.0, lo), np.where(zero, 0.0, hi)
        return Batch(*_clean(lo, hi))

    __rmul__ = __mul__

    def __truediv__(self, other):
        """Outward quotient; a divisor touching 0 at one end (0 itself is outside the
        domain, as in the arb end-point arithmetic and the engine) gives a half-line when the
        numerator has one sign, else the whole line."""
        o = const(other)
        a, b, c, d = (np.asarray(v, dtype=np.float64) for v in (self.lo, self.hi, o.lo, o.hi))
        zero = (c <= 0) & (d >= 0)
        with _err():
            with _D:
                lo = np.minimum(np.minimum(a / c, a / d), np.minimum(b / c, b / d))
                lo_d, hi_c = a / d, b / c  # [0, d] with a >= 0; [c, 0] with b <= 0
            with _U:
                hi = np.maximum(np.maximum(a / c, a / d), np.maximum(b / c, b / d))
                hi_d, hi_cc = b / d, a / c  # [0, d] with b <= 0; [c, 0] with a >= 0
        up0 = (c == 0) & (d > 0)
        dn0 = (d == 0) & (c < 0)
        cases = [(up0 & (a >= 0), lo_d, _INF), (up0 & (b <= 0), -_INF, hi_d),
                 (dn0 & (a >= 0), -_INF, hi_cc), (dn0 & (b <= 0), hi_c, _INF)]
        lo, hi = np.where(zero, -_INF, lo), np.where(zero, _INF, hi)
        for mask, l_, h_ in cases:
            lo, hi = np.where(mask, l_, lo), np.where(mask, h_, hi)
        num0 = (a == 0) & (b == 0)  # 0 / y = 0 for every y != 0 of the range
        lo, hi = np.where(num0, 0.0, lo), np.where(num0, 0.0, hi)
        return Batch(*_clean(lo, hi))

    def __rtruediv__(self, other):
        return const(other) / self

    def sqr(self):
        """``x**2``: the squares of the smallest and largest ``|x|`` (>= 0 always)."""
        m = abs(self)
        with _err():
            with _D:
                lo = m.lo * m.lo
            with _U:
                hi = m.hi * m.hi
        return Batch(*_clean(lo, hi))

    def pow(self, n: int):
        """``x**n`` for an integer ``n >= 1`` by repeated products in each rounding mode."""
        n = int(n)
        if n < 1:
            raise Unsupported(f"power {n}")
        if n == 1:
            return self
        if n % 2 == 0:
            m = abs(self)
            return Batch(*_clean(_power(m.lo, n, _D), _power(m.hi, n, _U)))
        # odd: increasing; a negative end is -(|end|**n) rounded the other way
        lo, hi = self.lo, self.hi
        lo_n = np.where(lo >= 0, _power(np.maximum(lo, 0.0), n, _D),
                        -_power(np.maximum(-lo, 0.0), n, _U))
        hi_n = np.where(hi >= 0, _power(np.maximum(hi, 0.0), n, _U),
                        -_power(np.maximum(-hi, 0.0), n, _D))
        return Batch(*_clean(lo_n, hi_n))

    def sqrt(self):
        """``sqrt`` of the non-negative part; the whole line where ``x`` is certainly < 0."""
        neg = self.hi < 0
        with _err():
            with _D:
                lo = np.sqrt(np.maximum(self.lo, 0.0))
            with _U:
                hi = np.sqrt(np.maximum(self.hi, 0.0))
        return Batch(*_clean(np.where(neg, -_INF, lo), np.where(neg, _INF, hi)))

    def intersection(self, other):
        """The intersection where it is not empty (callers test :meth:`overlaps` first)."""
        o = const(other)
        return Batch(np.maximum(self.lo, o.lo), np.minimum(self.hi, o.hi))

    def overlaps(self, other):
        o = const(other)
        return (self.lo <= o.hi) & (o.lo <= self.hi)

    def finite(self):
        return np.isfinite(self.lo) & np.isfinite(self.hi)

    def certainly_positive(self):
        return self.lo > 0

    def certainly_negative(self):
        return self.hi < 0


def _power(x, n: int, mode):
    """``x**n`` for ``x >= 0`` by binary powering, every product rounded by ``mode``."""
    with _err(), mode:
        out, base = None, x
        while n:
            if n & 1:
                out = base if out is None else out * base
            n >>= 1
            if n:
                base = base * base
    return out


class Truth:
    """Three-valued truth over a batch: ``yes`` (certainly true) and ``no`` (certainly false)."""

    __slots__ = ("yes", "no")

    def __init__(self, yes, no):
        self.yes, self.no = yes, no

    def __and__(self, other):
        return Truth(self.yes & other.yes, self.no | other.no)

    def __or__(self, other):
        return Truth(self.yes | other.yes, self.no & other.no)

    def __invert__(self):
        return Truth(self.no, self.yes)

    def __bool__(self):
        raise TypeError("a Truth is three-valued over a batch: use .yes or .no")
