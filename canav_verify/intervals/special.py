"""Interval enclosures of the model's non-arithmetic nodes: Heaviside, DiracDelta, Piecewise,
unit vectors.

These are the enclosures the interval printer emits for SymPy ``Heaviside``, ``Piecewise`` and
the custom ``UnitX``/``UnitY`` of :mod:`canav_verify.symbolic.functions`.
"""

from __future__ import annotations

import numpy as np

from canav_verify.errors import ArgumentError
from canav_verify.intervals.arith import (
    Interval,
    _make,
    as_interval,
    intersect,
    sqr,
    sqrt,
)
from canav_verify.intervals.truth import Truth

__all__ = ["dirac_delta", "heaviside", "piecewise", "sign", "unit_x", "unit_y"]

_UNIT = _make(-1.0, 1.0)


def heaviside(x, h0=0.5) -> Interval:
    """Enclosure of ``Heaviside(x, h0)``: 1 where ``x > 0``, 0 where ``x < 0``, otherwise the
    hull of 0, 1 and ``h0`` (``[0, 1]`` for the default ``h0 = 1/2``).

    Parameters
    ----------
    x : Interval or float
    h0 : Interval or float, optional
        Value at ``x == 0`` (SymPy's second argument).
    """
    x, h0 = as_interval(x), as_interval(h0)
    pos = x.lo > 0.0
    neg = x.hi < 0.0
    lo = np.where(pos, 1.0, np.where(neg, 0.0, np.minimum(0.0, h0.lo)))
    hi = np.where(pos, 1.0, np.where(neg, 0.0, np.maximum(1.0, h0.hi)))
    return _make(lo, hi)


def sign(x) -> Interval:
    """Enclosure of ``sign(x)`` (-1, 0 or 1; SymPy's ``sign(0) = 0``): ``[sign(lo), sign(hi)]``,
    exact because ``sign`` is non-decreasing.

    Parameters
    ----------
    x : Interval or float
    """
    x = as_interval(x)
    return _make(np.sign(x.lo), np.sign(x.hi))


def piecewise(*pairs) -> Interval:
    """Enclosure of ``Piecewise((v0, c0), (v1, c1), ...)``: the hull of the branches that can
    be taken.

    Branch ``k`` can be taken where ``c_k`` is not certainly false and no earlier condition is
    certainly true. Where no branch can be taken (the Piecewise is undefined there) the result
    is the whole line.

    Parameters
    ----------
    *pairs : (Interval or float, Truth or bool)
        Branch values and conditions, in SymPy's order.
    """
    if not pairs:
        raise ArgumentError("pairs: Piecewise needs at least one (value, condition) pair")
    lo = hi = None
    decided = np.False_  # an earlier condition is certainly true
    for value, cond in pairs:
        value = as_interval(value)
        if isinstance(cond, bool | np.bool_):
            cond = Truth.constant(bool(cond))
        if not isinstance(cond, Truth):
            raise ArgumentError(
                f"pairs: condition must be a Truth or bool, got {type(cond).__name__}"
            )
        can = ~cond.no & ~decided
        if lo is None:
            lo = np.where(can, value.lo, np.inf)
            hi = np.where(can, value.hi, -np.inf)
        else:
            lo = np.where(can, np.minimum(lo, value.lo), lo)
            hi = np.where(can, np.maximum(hi, value.hi), hi)
        decided = decided | cond.yes
    undefined = lo > hi
    if undefined.any():
        lo = np.where(undefined, -np.inf, lo)
        hi = np.where(undefined, np.inf, hi)
    return _make(lo, hi)


def _unit(component, ax, ay) -> Interval:
    natural = as_interval(component) / sqrt(sqr(ax) + sqr(ay))
    return intersect(
        natural, _UNIT
    )  # the natural enclosure contains the value, which is in [-1, 1]


def unit_x(ax, ay) -> Interval:
    """Enclosure of ``UnitX(ax, ay) = ax / sqrt(ax**2 + ay**2)`` (0 at the origin).

    The natural enclosure intersected with ``[-1, 1]``; on boxes touching the origin the
    division rules of :mod:`canav_verify.intervals.arith` give a half-line or the whole line,
    and the result is a sub-interval of ``[-1, 1]`` that contains 0.
    """
    return _unit(ax, ax, ay)


def unit_y(ax, ay) -> Interval:
    """Enclosure of ``UnitY(ax, ay) = ay / sqrt(ax**2 + ay**2)`` (0 at the origin)."""
    return _unit(ay, ax, ay)


def dirac_delta(x, k: int = 0) -> Interval:
    """Enclosure of SymPy's ``DiracDelta(x, k)`` where it appears in a derivative of a kink.

    It is 0 wherever ``x != 0``; a box that reaches ``x = 0`` contains a point where the
    expression it came from is not differentiable (eq 51's path-loss kink, the chord's
    ``Max``): there the enclosure is ``[0, inf]`` (``k = 0``, a non-negative mass) or the whole
    line (``k >= 1``), never a finite value.

    Parameters
    ----------
    x : Interval or float
    k : int, optional
        Order of the derivative (SymPy's second argument).
    """
    x = as_interval(x)
    away = (x.lo > 0.0) | (x.hi < 0.0)
    lo = np.where(away, 0.0, 0.0 if k == 0 else -np.inf)
    return _make(lo, np.where(away, 0.0, np.inf))
