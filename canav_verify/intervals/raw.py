"""Interval primitives on raw end arrays, for generated contractor code (issue 21).

The same outward-rounded arithmetic as :mod:`canav_verify.intervals.arith` (each IEEE result
moved one ulp outward), without :class:`~canav_verify.intervals.arith.Interval` objects: every
function takes and returns the end arrays ``lo, hi`` (one interval per box), so the straight-line
code of :mod:`canav_verify.bounds.contractor` pays only for the numpy operations. Callers run
inside ``np.errstate(all="ignore")``.

* Forward operations (``add``, ``shift``, ``neg``, ``scale``, ``mul``, ``sqr``, ``sqrt``,
  ``iabs``, ``imax``, ``imin``) return NaN-free ends, as in :mod:`arith` (a NaN end becomes the
  whole line).
* Backward operations (``*_inv``) return a *candidate* for a child: every point of the child
  consistent with the parent's range lies in it. A candidate end may be NaN (``inf - inf``):
  :func:`narrow` intersects with ``np.fmax``/``np.fmin``, which ignore a NaN, so a NaN end only
  means "no information". (Rounding a NaN gives ``+inf`` or NaN upward and ``-inf`` or NaN
  downward, see :mod:`canav_verify.intervals.rounding`: again no information.) An empty
  candidate (``lo > hi``) proves the box holds no consistent point.
"""

from __future__ import annotations

import numpy as np

from canav_verify.intervals.rounding import _down, _up

__all__ = ["add", "add_inv", "iabs", "iabs_inv", "imax", "imax_inv", "imin", "imin_inv", "mul",
           "mul_inv", "narrow", "neg", "scale", "scale_inv", "shift", "shift_inv", "sqr",
           "sqr_inv", "sqrt", "sqrt_inv", "whole_where_nan", "zero_factor"]

_INF = np.inf


def whole_where_nan(lo, hi):
    """Turn every element with a NaN end into the whole line (rounding needs NaN-free input)."""
    bad = np.isnan(lo)
    bad |= np.isnan(hi)
    if bad.any():
        lo = np.where(bad, -_INF, lo)
        hi = np.where(bad, _INF, hi)
    return lo, hi


# ---- forward ---------------------------------------------------------------------------------
def add(al, ah, bl, bh):
    """``a + b``."""
    lo, hi = whole_where_nan(al + bl, ah + bh)  # inf - inf
    return _down(lo), _up(hi)


def shift(al, ah, c: float):
    """``a + c`` for a finite double ``c``."""
    return _down(al + c), _up(ah + c)


def neg(al, ah):
    """``-a`` (exact)."""
    return -ah, -al


def scale(al, ah, c: float):
    """``c * a`` for a finite non-zero double ``c``."""
    if c > 0.0:
        return _down(al * c), _up(ah * c)
    return _down(ah * c), _up(al * c)


def mul(al, ah, bl, bh):
    """``a * b``."""
    p1, p2, p3, p4 = al * bl, al * bh, ah * bl, ah * bh
    lo = np.minimum(np.minimum(p1, p2), np.minimum(p3, p4))  # propagates NaN (0 * inf)
    hi = np.maximum(np.maximum(p1, p2), np.maximum(p3, p4))
    lo, hi = whole_where_nan(lo, hi)
    return zero_factor(al, ah, bl, bh, _down(lo), _up(hi))  # [0, 0] * x = [0, 0]


def zero_factor(al, ah, bl, bh, lo, hi):
    """A product with a factor exactly ``[0, 0]`` is ``[0, 0]``, whatever the other factor.

    Sound: the other factor's enclosure is a closed set of reals (an infinite end bounds the
    reals, it is never a value), and ``0 x = 0`` for every real ``x``; without the rule
    ``0 * inf`` gives the whole line (a removable ``Heaviside(r - 1) q / r`` at ``r = 0``).
    """
    zero = ((al == 0.0) & (ah == 0.0)) | ((bl == 0.0) & (bh == 0.0))
    if np.any(zero):
        lo, hi = np.where(zero, 0.0, lo), np.where(zero, 0.0, hi)
    return lo, hi


def _magnitudes(l, h):
    return np.maximum(np.maximum(l, -h), 0.0), np.maximum(-l, h)


def sqr(l, h):
    """``a**2`` (no dependency effect)."""
    mig, mag = _magnitudes(l, h)
    return np.maximum(_down(mig * mig), 0.0), _up(mag * mag)


def sqrt(l, h):
    """Square root, lower end clamped at 0; an interval below 0 gives ``[0, inf]``."""
    lo = np.maximum(_down(np.sqrt(np.maximum(l, 0.0))), 0.0)
    hi = np.sqrt(h)
    return lo, _up(np.where(np.isnan(hi), _INF, hi))


def iabs(l, h):
    """``|a|`` (exact)."""
    return _magnitudes(l, h)


def imax(al, ah, bl, bh):
    """``max(a, b)`` (exact)."""
    return np.maximum(al, bl), np.maximum(ah, bh)


def imin(al, ah, bl, bh):
    """``min(a, b)`` (exact)."""
    return np.minimum(al, bl), np.minimum(ah, bh)


# ---- backward (candidates for the children of a node known to lie in [zl, zh]) ---------------
def add_inv(zl, zh, al, ah, bl, bh):
    """``z = a + b``: ``a`` in ``z - b``, ``b`` in ``z - a``."""
    return _down(zl - bh), _up(zh - bl), _down(zl - ah), _up(zh - al)


def shift_inv(zl, zh, c: float):
    """``z = a + c``: ``a`` in ``z - c``."""
    return _down(zl - c), _up(zh - c)


def neg_inv(zl, zh):
    """``z = -a``: ``a`` in ``-z``."""
    return -zh, -zl


def scale_inv(zl, zh, c: float):
    """``z = c a`` (``c`` a non-zero double): ``a`` in ``z / c``."""
    if c > 0.0:
        return _down(zl / c), _up(zh / c)
    return _down(zh / c), _up(zl / c)


def _quotient(zl, zh, bl, bh):
    """``z / b`` where ``b`` excludes 0 (the whole line elsewhere)."""
    q1, q2, q3, q4 = zl / bl, zl / bh, zh / bl, zh / bh
    lo = _down(np.minimum(np.minimum(q1, q2), np.minimum(q3, q4)))
    hi = _up(np.maximum(np.maximum(q1, q2), np.maximum(q3, q4)))
    excl = (bl > 0.0) | (bh < 0.0)
    return np.where(excl, lo, -_INF), np.where(excl, hi, _INF)


def mul_inv(zl, zh, al, ah, bl, bh):
    """``z = a b``: ``a`` in ``z / b`` where ``b`` excludes 0, and ``b`` in ``z / a``."""
    return (*_quotient(zl, zh, bl, bh), *_quotient(zl, zh, al, ah))


_EMPTY = (_INF, -_INF)


def _branches(xl, xh, rl, rh):
    """``x`` narrowed to ``{t : |t| in [rl, rh]}``, ``0 <= rl``: the hull of the branches
    ``[rl, rh]`` and ``[-rh, -rl]`` that meet ``x`` (empty where neither does)."""
    # x starting above -rl misses the negative branch (lo from the positive one), x ending
    # below rl misses the positive one; a branch x misses entirely leaves lo > hi
    lo = np.where(xl > -rl, np.maximum(xl, rl), np.maximum(xl, -rh))
    hi = np.where(xh < rl, np.minimum(xh, -rl), np.minimum(xh, rh))
    return lo, hi


def sqr_inv(zl, zh, xl, xh):
    """``z = x**2``: ``|x|`` in ``sqrt(z)``; empty where ``z < 0``."""
    pos = zl > 0.0
    rh = _up(np.sqrt(np.maximum(zh, 0.0)))
    if pos.any():
        rl = np.maximum(_down(np.sqrt(np.maximum(zl, 0.0))), 0.0)
        lo, hi = _branches(xl, xh, rl, rh)
    else:  # |x| in [0, rh]: the two branches meet at 0, their union is [-rh, rh]
        lo, hi = np.maximum(xl, -rh), np.minimum(xh, rh)
    neg_z = zh < 0.0
    if not neg_z.any():
        return lo, hi
    return np.where(neg_z, _INF, lo), np.where(neg_z, -_INF, hi)


def sqrt_inv(zl, zh, xl, xh):
    """``z = sqrt(x)``: ``x`` in ``[max(zl, 0)**2, zh**2]``; empty where ``z < 0``."""
    zc = np.maximum(zl, 0.0)
    neg_z = zh < 0.0
    return np.where(neg_z, _INF, _down(zc * zc)), np.where(neg_z, -_INF, _up(zh * zh))


def iabs_inv(zl, zh, xl, xh):
    """``z = |x|``: ``x`` in ``[-zh, -zl] u [zl, zh]`` (hull); empty where ``z < 0``."""
    lo, hi = _branches(xl, xh, np.maximum(zl, 0.0), zh)
    neg_z = zh < 0.0
    return np.where(neg_z, _INF, lo), np.where(neg_z, -_INF, hi)


def imax_inv(zl, zh, al, ah, bl, bh):
    """``z = max(a, b)``: both ``<= zh``; where one is certainly below ``zl`` the other is the
    maximum, so it is ``>= zl``."""
    return np.where(bh < zl, zl, -_INF), zh, np.where(ah < zl, zl, -_INF), zh


def imin_inv(zl, zh, al, ah, bl, bh):
    """``z = min(a, b)``: both ``>= zl``; where one is certainly above ``zh`` the other is the
    minimum, so it is ``<= zh``."""
    return zl, np.where(bl > zh, zh, _INF), zl, np.where(al > zh, zh, _INF)


def narrow(ol, oh, cl, ch, empty):
    """``[ol, oh]`` intersected with the candidate ``[cl, ch]`` (NaN ends ignored).

    Elements that become empty set ``empty`` (their box holds no consistent point) and keep the
    old ends, so the arithmetic that follows stays well defined.
    """
    nl, nh = np.fmax(ol, cl), np.fmin(oh, ch)
    if (nl <= nh).all():  # the common case: no NaN end, nothing emptied (one test for both)
        return nl, nh
    # (brackets, round 5) the one-ulp step of a negative NaN (inf - inf, inf / inf) is a
    # signalling NaN, which fmax/fmin do not ignore: such an end means "no information" too
    nan_l, nan_h = np.isnan(nl), np.isnan(nh)
    if nan_l.any() or nan_h.any():
        nl, nh = np.where(nan_l, ol, nl), np.where(nan_h, oh, nh)
    dead = ~(nl <= nh)
    if dead.any():
        empty |= dead
        nl, nh = np.where(dead, ol, nl), np.where(dead, oh, nh)
    return nl, nh
