"""Backward (projection) operators of interval arithmetic: the inverses HC4-revise needs.

For a node ``z = op(x, y, ...)`` whose value is known to lie in ``Z`` (from the constraint on an
ancestor), the backward operator returns the children narrowed to what is consistent with it:
every point of the children's boxes with ``op(x, y) in Z`` is kept. Each candidate is computed
with the outward-rounded operations of :mod:`canav_verify.intervals.arith` (one ulp outward per
operation), then intersected with the child's current interval; the result may be empty
(``lo > hi``: no consistent point, see :meth:`~canav_verify.intervals.arith.Interval.is_empty`).
Where an inverse is not a single interval or not defined (a divisor containing 0, an even root
of a range reaching both signs) the child is left as it is: a backward operator may only ever
under-narrow, never remove a consistent point.

Every function is vectorized (one interval per box) and quiet (no floating-point warnings).
"""

from __future__ import annotations

import numpy as np

from canav_verify.intervals.arith import Interval, _make, intersect, sqr, sqrt
from canav_verify.intervals.rounding import _down, _up

__all__ = ["abs_inv", "add_inv", "max_inv", "min_inv", "mul_inv", "pow_inv", "recip_inv",
           "sqr_inv", "sqrt_inv"]

_INF = np.inf


def _quiet(func):
    return np.errstate(all="ignore")(func)


def _excludes_zero(x: Interval) -> np.ndarray:
    return (x.lo > 0.0) | (x.hi < 0.0)


def _where(mask, new: Interval, old: Interval) -> Interval:
    """``new`` where ``mask``, else ``old`` (elementwise)."""
    return _make(np.where(mask, new.lo, old.lo), np.where(mask, new.hi, old.hi))


def _sum(parts) -> Interval:
    out = parts[0]
    for p in parts[1:]:
        out = out + p
    return out


def _prod(parts) -> Interval:
    out = parts[0]
    for p in parts[1:]:
        out = out * p
    return out


def _others(parts, combine) -> list:
    """For each ``i``: ``combine`` of every part but the ``i``-th (prefix and suffix folds)."""
    n = len(parts)
    if n == 1:
        return [None]
    pre = [parts[0]]
    for p in parts[1:-1]:
        pre.append(combine([pre[-1], p]))
    suf = [parts[-1]]
    for p in reversed(parts[1:-1]):
        suf.append(combine([p, suf[-1]]))
    suf.reverse()  # suf[i] = combine(parts[i + 1:])
    out = [suf[0]]
    for i in range(1, n - 1):
        out.append(combine([pre[i - 1], suf[i]]))
    out.append(pre[-1])
    return out


@_quiet
def add_inv(z: Interval, parts: list) -> list:
    """``z = sum(parts)``: each part narrowed to ``z - (sum of the others)``."""
    rest = _others(parts, _sum)
    if rest[0] is None:
        return [intersect(parts[0], z)]
    return [intersect(p, z - r) for p, r in zip(parts, rest, strict=True)]


@_quiet
def mul_inv(z: Interval, parts: list) -> list:
    """``z = prod(parts)``: each part narrowed to ``z / (product of the others)``.

    Only where the product of the others excludes 0 (elsewhere any value of the part is
    consistent when that product is 0).
    """
    rest = _others(parts, _prod)
    if rest[0] is None:
        return [intersect(parts[0], z)]
    out = []
    for p, r in zip(parts, rest, strict=True):
        cand = intersect(p, z / r)
        out.append(_where(_excludes_zero(r), cand, p))
    return out


@_quiet
def recip_inv(z: Interval, x: Interval) -> Interval:
    """``z = 1 / x``: ``x`` narrowed to ``1 / z`` where ``z`` excludes 0."""
    cand = intersect(x, 1.0 / z)
    return _where(_excludes_zero(z), cand, x)


def _branches(x: Interval, r: Interval) -> Interval:
    """``x`` narrowed to ``{t : |t| in r}`` with ``r >= 0`` (the hull of the two branches that
    meet ``x``; where both do, ``[-r.hi, r.hi]``)."""
    pos = _make(r.lo, r.hi)
    neg = _make(-r.hi, -r.lo)
    xp, xn = intersect(x, pos), intersect(x, neg)
    has_p = xp.lo <= xp.hi
    has_n = xn.lo <= xn.hi
    lo = np.where(has_n, xn.lo, np.where(has_p, xp.lo, _INF))
    hi = np.where(has_p, xp.hi, np.where(has_n, xn.hi, -_INF))
    return _make(lo, hi)


@_quiet
def sqr_inv(z: Interval, x: Interval) -> Interval:
    """``z = x**2``: ``|x|`` in ``sqrt(z)`` (both branches kept where ``x`` meets both)."""
    zc = _make(np.maximum(z.lo, 0.0), z.hi)
    empty = z.hi < 0.0
    r = sqrt(_make(zc.lo, np.maximum(zc.hi, 0.0)))
    out = _branches(x, r)
    return _where(empty, _make(np.full(x.shape, _INF), np.full(x.shape, -_INF)), out)


@_quiet
def sqrt_inv(z: Interval, x: Interval) -> Interval:
    """``z = sqrt(x)``: ``x`` narrowed to ``z**2`` (``z`` clamped at 0 first)."""
    zc = _make(np.maximum(z.lo, 0.0), z.hi)
    empty = z.hi < 0.0
    cand = intersect(x, sqr(_make(zc.lo, np.maximum(zc.hi, 0.0))))
    return _where(empty, _make(np.full(x.shape, _INF), np.full(x.shape, -_INF)), cand)


def _pow_checked(base, n, rnd):
    out = base
    for _ in range(n - 1):
        out = rnd(out * base)
    return out


@_quiet
def _root_down(v, n: int):
    """A double ``r <= v**(1/n)`` for ``v >= 0`` (checked: ``r**n <= v`` rounded up)."""
    r = np.power(v, 1.0 / n)
    for _ in range(4):
        r = _down(r)
    r = np.maximum(r, 0.0)
    ok = _pow_checked(r, n, _up) <= v
    return np.where(v == _INF, _INF, np.where(ok, r, 0.0))  # 0 is a root bound of any v >= 0


@_quiet
def _root_up(v, n: int):
    """A double ``r >= v**(1/n)`` for ``v >= 0`` (checked: ``r**n >= v`` rounded down)."""
    r = np.power(v, 1.0 / n)
    for _ in range(4):
        r = _up(r)
    ok = _pow_checked(r, n, _down) >= v
    return np.where(ok, r, _INF)


@_quiet
def pow_inv(z: Interval, x: Interval, n: int) -> Interval:
    """``z = x**n`` for an integer ``n >= 2``: ``x`` narrowed to the real ``n``-th roots of ``z``.

    Odd ``n``: ``t -> t**n`` is increasing, ``x`` in ``[root(z.lo), root(z.hi)]`` (signed).
    Even ``n``: ``|x|`` in ``[root(max(z.lo, 0)), root(z.hi)]``, as for ``sqr``.
    """
    if n == 2:
        return sqr_inv(z, x)
    if n % 2 == 1:
        lo = np.where(z.lo >= 0.0, _root_down(np.maximum(z.lo, 0.0), n),
                      -_root_up(np.maximum(-z.lo, 0.0), n))
        hi = np.where(z.hi >= 0.0, _root_up(np.maximum(z.hi, 0.0), n),
                      -_root_down(np.maximum(-z.hi, 0.0), n))
        return intersect(x, _make(lo, hi))
    empty = z.hi < 0.0
    r = _make(_root_down(np.maximum(z.lo, 0.0), n), _root_up(np.maximum(z.hi, 0.0), n))
    out = _branches(x, r)
    return _where(empty, _make(np.full(x.shape, _INF), np.full(x.shape, -_INF)), out)


@_quiet
def abs_inv(z: Interval, x: Interval) -> Interval:
    """``z = |x|``: ``x`` in ``[-z.hi, -z.lo] u [z.lo, z.hi]`` (hull where ``x`` meets both)."""
    empty = z.hi < 0.0
    out = _branches(x, _make(np.maximum(z.lo, 0.0), np.maximum(z.hi, 0.0)))
    return _where(empty, _make(np.full(x.shape, _INF), np.full(x.shape, -_INF)), out)


@_quiet
def max_inv(z: Interval, a: Interval, b: Interval) -> tuple[Interval, Interval]:
    """``z = max(a, b)``: both are ``<= z.hi``; where one is certainly below ``z.lo`` the other
    is the maximum, so it lies in ``z``."""
    cap = _make(np.full(z.shape, -_INF), z.hi)
    a2, b2 = intersect(a, cap), intersect(b, cap)
    a2 = _where(b.hi < z.lo, intersect(a2, z), a2)
    b2 = _where(a.hi < z.lo, intersect(b2, z), b2)
    return a2, b2


@_quiet
def min_inv(z: Interval, a: Interval, b: Interval) -> tuple[Interval, Interval]:
    """``z = min(a, b)``: ``min(a, b) = -max(-a, -b)``."""
    na, nb = max_inv(-z, -a, -b)
    return -na, -nb
