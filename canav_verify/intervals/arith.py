"""Vectorized outward-rounded interval arithmetic on float64 arrays (DESIGN section 4).

An :class:`Interval` holds two float64 arrays ``lo <= hi`` of one shape: one interval per
element (per box). Every operation computes its ends with IEEE round-to-nearest and then moves
each end one ulp outward (:mod:`canav_verify.intervals.rounding`); because ``+ - * /`` and
``sqrt`` are correctly rounded this encloses the exact result. Exact operations (negation,
``abs``, ``min``, ``max``, hull, intersection) are not widened.

Conventions:

* The whole line is ``[-inf, inf]``. A NaN produced by an end computation (``inf - inf``,
  ``0 * inf``, ``inf / inf``) makes that element the whole line; results never contain NaN.
  The one exception is a product with a factor exactly ``[0, 0]``: it is ``[0, 0]`` (the other
  factor's values are reals, even when its enclosure has an infinite end), and so is a quotient
  with a dividend exactly ``[0, 0]`` (``0 / y = 0`` for every ``y != 0``), as in the checker's
  arb end-point arithmetic.
* Division by an interval containing 0 gives the enclosure of the quotient over the non-zero
  divisors: a half-line when the divisor only touches 0 at one end and the dividend has one sign
  (``1 / [0, 2] = [0.5, inf]``), the whole line otherwise.
* ``sqrt`` clamps the lower end at 0. An interval entirely below 0 (no real square root: an
  error in the model) gives ``[0, inf]``, never NaN.
* A float or int operand is an exact point (an int that is not a double is enclosed with
  :func:`const`). Use :func:`const` for decimals such as ``"0.3"``.
* Only :func:`intersect` can return an empty interval (``lo > hi``); see
  :meth:`Interval.is_empty`.
* Results are immutable: their arrays are read-only; 0-d arrays hold scalar intervals.
"""

from __future__ import annotations

import numbers

import numpy as np

from canav_verify.errors import ArgumentError
from canav_verify.intervals.constants import double_enclosure, exact_values
from canav_verify.intervals.raw import whole_where_nan, zero_factor
from canav_verify.intervals.rounding import _down, _up
from canav_verify.intervals.truth import Truth

__all__ = [
    "Interval",
    "as_interval",
    "const",
    "eq",
    "ge",
    "gt",
    "hull",
    "iabs",
    "imax",
    "imin",
    "intersect",
    "le",
    "lt",
    "ne",
    "pow_int",
    "sqr",
    "sqrt",
]

_INF = np.inf
_EXACT_INT = 2**53


def _quietly(func):
    """Run ``func`` under its own ``np.errstate(all="ignore")`` (re-entrant, one per function)."""
    return np.errstate(all="ignore")(func)


def _frozen(a) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    if a.flags.writeable:
        a.flags.writeable = False
    return a


def _make(lo, hi) -> Interval:
    """Wrap freshly computed NaN-free end arrays (no validation: internal use)."""
    iv = object.__new__(Interval)
    lo = _frozen(lo)
    hi = _frozen(hi)
    if lo.shape != hi.shape:
        lo, hi = (_frozen(np.array(a)) for a in np.broadcast_arrays(lo, hi))
    object.__setattr__(iv, "lo", lo)
    object.__setattr__(iv, "hi", hi)
    return iv


def _scalar(value):
    """An operand as an exact finite double, or ``None`` when it is not a plain number."""
    if isinstance(value, float | np.floating):
        v = float(value)
        return v if np.isfinite(v) else None
    if isinstance(value, numbers.Integral) and not isinstance(value, bool | np.bool_):
        v = int(value)
        return float(v) if -_EXACT_INT <= v <= _EXACT_INT else None
    return None


def _operand(value) -> Interval | None:
    """Coerce an operand to an Interval (exact points; big ints enclosed) or ``None``."""
    if isinstance(value, Interval):
        return value
    c = _scalar(value)
    if c is not None:
        return _make(c, c)  # an exact finite double: no validation needed
    if isinstance(value, bool | np.bool_):
        return None
    if isinstance(value, numbers.Integral):
        return const(int(value))
    if isinstance(value, float | np.floating | np.ndarray | list | tuple):
        return Interval.point(value)
    return None


def as_interval(value) -> Interval:
    """Return ``value`` as an :class:`Interval` (floats and float arrays become exact points).

    Parameters
    ----------
    value : Interval, float, int or array_like of float
        The value; ints that are not doubles are enclosed with :func:`const`.

    Returns
    -------
    Interval
    """
    iv = _operand(value)
    if iv is None:
        raise ArgumentError(f"value: cannot be used as an interval: {type(value).__name__}")
    return iv


class Interval:
    """Elementwise closed intervals ``[lo, hi]`` of float64 (immutable).

    Parameters
    ----------
    lo, hi : array_like of float
        Lower and upper ends, broadcast to one shape; no NaN, ``lo <= hi``. Infinite ends are
        allowed. The arrays are copied.

    Raises
    ------
    ArgumentError
        When an end is not numeric, contains NaN, or ``lo > hi`` somewhere.
    """

    __slots__ = ("lo", "hi")
    __array_ufunc__ = None  # numpy defers to our reflected operators: ndarray + Interval works

    def __init__(self, lo, hi):
        ends = []
        for name, end in (("lo", lo), ("hi", hi)):
            try:
                a = np.array(end, dtype=np.float64)
            except (TypeError, ValueError) as exc:
                raise ArgumentError(f"{name}: not a real number or array: {end!r}") from exc
            if np.isnan(a).any():
                raise ArgumentError(f"{name}: contains NaN")
            ends.append(a)
        try:
            lo_a, hi_a = (np.array(a) for a in np.broadcast_arrays(*ends))
        except ValueError as exc:
            raise ArgumentError(
                f"hi: shape {ends[1].shape} does not broadcast with lo shape {ends[0].shape}"
            ) from exc
        if (lo_a > hi_a).any():
            k = int(np.flatnonzero((lo_a > hi_a).ravel())[0])
            raise ArgumentError(
                f"lo: must be <= hi, got lo={lo_a.ravel()[k]!r} > hi={hi_a.ravel()[k]!r} at flat index {k}"
            )
        object.__setattr__(self, "lo", _frozen(lo_a))
        object.__setattr__(self, "hi", _frozen(hi_a))

    def __setattr__(self, name, value):
        raise AttributeError("Interval is immutable")

    def __delattr__(self, name):
        raise AttributeError("Interval is immutable")

    # -- construction -------------------------------------------------------------------------
    @classmethod
    def point(cls, x) -> Interval:
        """Degenerate intervals ``[x, x]`` (``x`` is taken as exact doubles; copied)."""
        return cls(x, x)

    @classmethod
    def whole(cls, shape=()) -> Interval:
        """The whole line ``[-inf, inf]`` in every element of an array of ``shape``."""
        return _make(np.full(shape, -_INF), np.full(shape, _INF))

    # -- array protocol -----------------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, ...]:
        """Shape of the end arrays."""
        return self.lo.shape

    @property
    def ndim(self) -> int:
        """Number of array dimensions."""
        return self.lo.ndim

    @property
    def size(self) -> int:
        """Number of intervals."""
        return self.lo.size

    def __getitem__(self, index) -> Interval:
        return _make(self.lo[index], self.hi[index])

    def __bool__(self):
        raise TypeError("the truth value of an Interval is undefined; compare with lt/le/gt/ge")

    def __repr__(self) -> str:
        if self.ndim == 0:
            return f"Interval({float(self.lo)!r}, {float(self.hi)!r})"
        return f"Interval(lo={self.lo!r}, hi={self.hi!r})"

    # -- measures -----------------------------------------------------------------------------
    @_quietly
    def width(self) -> np.ndarray:
        """``hi - lo`` rounded up (an upper bound of the exact width; inf for infinite ends)."""
        w = self.hi - self.lo
        return _up(np.where(np.isnan(w), 0.0, w))  # [inf, inf] and [-inf, -inf] are points

    @_quietly
    def mid(self) -> np.ndarray:
        """A point inside each interval: the midpoint for finite ends, 0 for the whole line,
        the finite end for a half-line."""
        m = 0.5 * self.lo + 0.5 * self.hi  # no overflow for finite ends
        m = np.where(np.isnan(m), 0.0, m)  # [-inf, inf]
        m = np.where(np.isinf(self.lo) & np.isfinite(self.hi), self.hi, m)
        m = np.where(np.isinf(self.hi) & np.isfinite(self.lo), self.lo, m)
        return np.clip(m, self.lo, self.hi)

    def contains(self, points) -> np.ndarray:
        """Elementwise ``lo <= points <= hi`` (broadcasting; NaN points are not contained)."""
        p = np.asarray(points, dtype=np.float64)
        return (self.lo <= p) & (p <= self.hi)

    def is_empty(self) -> np.ndarray:
        """Elementwise ``lo > hi`` (only :func:`intersect` produces empty intervals)."""
        return self.lo > self.hi

    # -- arithmetic ---------------------------------------------------------------------------
    def __neg__(self) -> Interval:
        return _make(-self.hi, -self.lo)

    def __pos__(self) -> Interval:
        return self

    def __abs__(self) -> Interval:
        return iabs(self)

    def __add__(self, other):
        c = _scalar(other)
        if c is not None:
            return _add_scalar(self, c)
        other = _operand(other)
        return NotImplemented if other is None else _add(self, other)

    __radd__ = __add__

    def __sub__(self, other):
        c = _scalar(other)
        if c is not None:
            return _add_scalar(self, -c)
        other = _operand(other)
        return NotImplemented if other is None else _add(self, -other)

    def __rsub__(self, other):
        c = _scalar(other)
        if c is not None:
            return _add_scalar(-self, c)
        other = _operand(other)
        return NotImplemented if other is None else _add(other, -self)

    def __mul__(self, other):
        c = _scalar(other)
        if c is not None and c != 0.0:
            return _mul_scalar(self, c)
        other = _operand(other)
        return NotImplemented if other is None else _mul(self, other)

    __rmul__ = __mul__

    def __truediv__(self, other):
        c = _scalar(other)
        if c is not None and c != 0.0:
            return _div_scalar(self, c)
        other = _operand(other)
        return NotImplemented if other is None else _div(self, other)

    def __rtruediv__(self, other):
        other = _operand(other)
        return NotImplemented if other is None else _div(other, self)

    def __pow__(self, n):
        if isinstance(n, numbers.Integral) and not isinstance(n, bool | np.bool_):
            return pow_int(self, int(n))
        return NotImplemented

    # -- comparisons (three-valued, see the end of this module) ------------------------------
    def __lt__(self, other):
        return lt(self, other)

    def __le__(self, other):
        return le(self, other)

    def __gt__(self, other):
        return gt(self, other)

    def __ge__(self, other):
        return ge(self, other)


# -- constants ---------------------------------------------------------------------------------
def const(value) -> Interval:
    """Enclose a constant exactly: a point when it is a double, else the doubles around it.

    Parameters
    ----------
    value : int, float, Fraction, Decimal, str, or SymPy Integer/Rational/Float
        See :func:`canav_verify.intervals.constants.exact_values` for what each type means
        (a SymPy ``Float`` encloses both its binary value and the decimal it was written as).

    Returns
    -------
    Interval
        A 0-d interval ``[lo, hi]`` with ``lo <= value <= hi``; ``lo`` and ``hi`` are adjacent
        doubles (or equal) for every exact value.
    """
    ends = [double_enclosure(q) for q in exact_values(value)]
    return _make(min(e[0] for e in ends), max(e[1] for e in ends))


# -- + - * / -----------------------------------------------------------------------------------
@_quietly
def _add(a: Interval, b: Interval) -> Interval:
    lo, hi = whole_where_nan(a.lo + b.lo, a.hi + b.hi)  # inf - inf
    return _make(_down(lo), _up(hi))


@_quietly
def _add_scalar(a: Interval, c: float) -> Interval:
    if c == 0.0:
        return a
    return _make(_down(a.lo + c), _up(a.hi + c))  # c finite: no NaN


@_quietly
def _mul(a: Interval, b: Interval) -> Interval:
    p1 = a.lo * b.lo
    p2 = a.lo * b.hi
    p3 = a.hi * b.lo
    p4 = a.hi * b.hi
    lo = np.minimum(np.minimum(p1, p2), np.minimum(p3, p4))  # np.minimum propagates NaN
    hi = np.maximum(np.maximum(p1, p2), np.maximum(p3, p4))
    lo, hi = whole_where_nan(lo, hi)  # 0 * inf
    lo, hi = _down(lo), _up(hi)
    return _make(*zero_factor(a.lo, a.hi, b.lo, b.hi, lo, hi))


@_quietly
def _mul_scalar(a: Interval, c: float) -> Interval:
    if c == 1.0:
        return a
    if c > 0.0:
        return _make(_down(a.lo * c), _up(a.hi * c))
    return _make(_down(a.hi * c), _up(a.lo * c))  # c finite, non-zero: no NaN


@_quietly
def _div_scalar(a: Interval, c: float) -> Interval:
    if c > 0.0:
        return _make(_down(a.lo / c), _up(a.hi / c))
    return _make(_down(a.hi / c), _up(a.lo / c))


@_quietly
def _div(a: Interval, b: Interval) -> Interval:
    q1 = a.lo / b.lo
    q2 = a.lo / b.hi
    q3 = a.hi / b.lo
    q4 = a.hi / b.hi
    lo = np.minimum(np.minimum(q1, q2), np.minimum(q3, q4))
    hi = np.maximum(np.maximum(q1, q2), np.maximum(q3, q4))
    zero = (b.lo <= 0.0) & (b.hi >= 0.0)
    if zero.any():
        # Divisor touching 0: enclose over the non-zero divisors (0 itself is outside the
        # domain). [0, bh]: a >= 0 gives [a.lo/bh, inf], a <= 0 gives [-inf, a.hi/bh];
        # [bl, 0]: a >= 0 gives [-inf, a.lo/bl], a <= 0 gives [a.hi/bl, inf]; else the line.
        nonneg = a.lo >= 0.0
        nonpos = a.hi <= 0.0
        upper_end = zero & (b.lo == 0.0) & (b.hi > 0.0)
        lower_end = zero & (b.hi == 0.0) & (b.lo < 0.0)
        lo = np.where(zero, -_INF, lo)
        hi = np.where(zero, _INF, hi)
        lo = np.where(upper_end & nonneg, q2, lo)
        lo = np.where(lower_end & nonpos, q3, lo)
        hi = np.where(upper_end & nonpos, q4, hi)
        hi = np.where(lower_end & nonneg, q1, hi)
    lo, hi = whole_where_nan(lo, hi)  # inf / inf, 0 / 0
    lo, hi = _down(lo), _up(hi)
    nought = (a.lo == 0.0) & (a.hi == 0.0)  # 0 / y = 0 for every y != 0 of the divisor
    if np.any(nought):
        lo, hi = np.where(nought, 0.0, lo), np.where(nought, 0.0, hi)
    return _make(lo, hi)


# -- elementary functions ----------------------------------------------------------------------
def _magnitudes(x: Interval):
    """(mignitude, magnitude): min and max of |t| over each interval (exact)."""
    mig = np.maximum(np.maximum(x.lo, -x.hi), 0.0)
    mag = np.maximum(-x.lo, x.hi)
    return mig, mag


@_quietly
def sqr(x) -> Interval:
    """``x**2`` without the dependency effect: ``sqr([-1, 1]) == [0, 1]``.

    Parameters
    ----------
    x : Interval or float
    """
    x = as_interval(x)
    mig, mag = _magnitudes(x)
    return _make(_down_nonneg(mig * mig), _up(mag * mag))


@_quietly
def sqrt(x) -> Interval:
    """Square root with the lower end clamped at 0 (never NaN).

    An interval entirely below 0 has no real square root (an error in the model) and gives
    ``[0, inf]``.

    Parameters
    ----------
    x : Interval or float
    """
    x = as_interval(x)
    lo = _down_nonneg(np.sqrt(np.maximum(x.lo, 0.0)))
    hi = np.sqrt(x.hi)
    hi = np.where(np.isnan(hi), _INF, hi)  # hi < 0: no real root
    return _make(lo, _up(hi))


def _down_nonneg(r):
    """Round down a result known to be >= 0 (a square, a root, a product of non-negatives):
    the lower end is clamped at 0 (rounding alone steps 0 to -5e-324)."""
    return np.maximum(_down(r), 0.0)


def _pow_nonneg(base, n: int, rnd):
    """``base**n`` for ``base >= 0`` by squaring, each product rounded with ``rnd``."""
    result = None
    while True:
        if n & 1:
            result = base if result is None else rnd(result * base)
        n >>= 1
        if not n:
            return result
        base = rnd(base * base)


@_quietly
def pow_int(x, n: int) -> Interval:
    """``x**n`` for an integer ``n`` (monotone-piece enclosure; even powers are non-negative).

    ``n == 0`` gives 1 (as SymPy's ``0**0``); ``n < 0`` is ``1 / x**(-n)`` with the division
    rules of this module.

    Parameters
    ----------
    x : Interval or float
    n : int
    """
    if not isinstance(n, numbers.Integral) or isinstance(n, bool | np.bool_):
        raise ArgumentError(f"n: must be an integer, got {n!r}")
    n = int(n)
    x = as_interval(x)
    if n < 0:
        return _div(_ONE, pow_int(x, -n))
    if n == 0:
        return _make(np.ones(x.shape), np.ones(x.shape))
    if n == 1:
        return x
    if n == 2:
        return sqr(x)
    if n % 2 == 0:
        mig, mag = _magnitudes(x)
        return _make(_pow_nonneg(mig, n, _down_nonneg), _pow_nonneg(mag, n, _up))
    # Odd n: t -> t**n is increasing; each end's power is rounded in its own direction.
    if (x.lo >= 0.0).all():
        return _make(_pow_nonneg(x.lo, n, _down_nonneg), _pow_nonneg(x.hi, n, _up))
    if (x.hi <= 0.0).all():
        return _make(-_pow_nonneg(-x.lo, n, _up), -_pow_nonneg(-x.hi, n, _down_nonneg))
    alo, ahi = np.abs(x.lo), np.abs(x.hi)
    lo = np.where(x.lo >= 0.0, _pow_nonneg(alo, n, _down_nonneg), -_pow_nonneg(alo, n, _up))
    hi = np.where(x.hi >= 0.0, _pow_nonneg(ahi, n, _up), -_pow_nonneg(ahi, n, _down_nonneg))
    return _make(lo, hi)


def iabs(x) -> Interval:
    """``|x|`` (exact): ``[mignitude, magnitude]``.

    Parameters
    ----------
    x : Interval or float
    """
    mig, mag = _magnitudes(as_interval(x))
    return _make(mig, mag)


def imin(a, b) -> Interval:
    """Elementwise ``min(a, b)`` (exact)."""
    a, b = as_interval(a), as_interval(b)
    return _make(np.minimum(a.lo, b.lo), np.minimum(a.hi, b.hi))


def imax(a, b) -> Interval:
    """Elementwise ``max(a, b)`` (exact)."""
    a, b = as_interval(a), as_interval(b)
    return _make(np.maximum(a.lo, b.lo), np.maximum(a.hi, b.hi))


def hull(a, b) -> Interval:
    """Smallest interval containing ``a`` and ``b`` (exact, elementwise)."""
    a, b = as_interval(a), as_interval(b)
    return _make(np.minimum(a.lo, b.lo), np.maximum(a.hi, b.hi))


def intersect(a, b) -> Interval:
    """Elementwise intersection (exact); empty where disjoint (``lo > hi``, see ``is_empty``)."""
    a, b = as_interval(a), as_interval(b)
    return _make(np.maximum(a.lo, b.lo), np.minimum(a.hi, b.hi))


_ONE = _make(1.0, 1.0)


# -- three-valued comparisons (canav_verify.intervals.truth) -------------------------------------
def _ends(value, name: str):
    c = _scalar(value)
    if c is not None:
        return c, c
    iv = _operand(value)
    if iv is None:
        raise ArgumentError(f"{name}: expected an Interval or a number, got {type(value).__name__}")
    return iv.lo, iv.hi


def lt(a: Interval | float, b: Interval | float) -> Truth:
    """``a < b``: yes where ``a.hi < b.lo``, no where ``a.lo >= b.hi``."""
    alo, ahi = _ends(a, "a")
    blo, bhi = _ends(b, "b")
    return Truth(ahi < blo, alo >= bhi)


def le(a: Interval | float, b: Interval | float) -> Truth:
    """``a <= b``: yes where ``a.hi <= b.lo``, no where ``a.lo > b.hi``."""
    alo, ahi = _ends(a, "a")
    blo, bhi = _ends(b, "b")
    return Truth(ahi <= blo, alo > bhi)


def gt(a: Interval | float, b: Interval | float) -> Truth:
    """``a > b`` (that is ``b < a``)."""
    return lt(b, a)


def ge(a: Interval | float, b: Interval | float) -> Truth:
    """``a >= b`` (that is ``b <= a``)."""
    return le(b, a)


def eq(a: Interval | float, b: Interval | float) -> Truth:
    """``a == b``: yes only for equal points, no where the intervals are disjoint."""
    alo, ahi = _ends(a, "a")
    blo, bhi = _ends(b, "b")
    yes = (alo == ahi) & (blo == bhi) & (alo == blo)
    return Truth(yes, (ahi < blo) | (alo > bhi))


def ne(a: Interval | float, b: Interval | float) -> Truth:
    """``a != b`` (the negation of :func:`eq`)."""
    return ~eq(a, b)
