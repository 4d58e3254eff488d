"""Monotone transforms of a bounded quantity (issues 16, 21): bound ``g = T(f)``, report ``f``.

For a product of non-negative factors ``f = prod_k a_k`` (eq 13's ``beta'`` clamped on F3,
``prod_k Max(beta'_k, epsilon)``) the engine bounds ``g = log f = sum_k log a_k`` instead: its
gradient ``sum_k grad a_k / a_k`` is well scaled where the product's inflates with every
factor, so the centred forms converge (paper-fig3 ``sup_beta``: relative gap 3.9e-2 in 200k
boxes for ``beta'``, 9.3e-4 in 170k for ``log beta'``). ``log`` is strictly increasing, so
``sup f = exp(sup g)``; a factor that is 0 makes ``g = -inf``, which a sup tolerates. The
bracket of ``f`` is ``[exp(lower g), exp(upper g)]`` rounded outward, and its proof tree is the
tree of ``g``; the certificate records the transform (``"log"``), and the checker builds its own
``g`` from the model's factors (:mod:`canav_verify.checker.transformed`) and replays the tree
against a lower bound of ``log`` of the recorded upper side.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import sympy as sp

from canav_verify.errors import ArgumentError
from canav_verify.intervals import elementary
from canav_verify.intervals.arith import Interval

__all__ = ["TRANSFORMS", "from_transformed", "log_claim", "log_forms", "log_of_factors",
           "nonnegative"]

TRANSFORMS = ("log",)
"""The monotone transforms a bracket may be bounded through (``g = log f``, sups only)."""


def nonnegative(factor) -> bool:
    """Whether a factor is ``>= 0`` everywhere by its form: a positive number, ``Max`` with a
    positive number among its arguments, a square root, or an even integer power."""
    a = sp.sympify(factor)
    if a.is_Number:
        return bool(a > 0)
    if isinstance(a, sp.Max):
        return any(t.is_Number and t > 0 for t in a.args)
    if isinstance(a, sp.Pow):
        e = a.exp
        return e == sp.Rational(1, 2) or (e.is_Integer and e % 2 == 0)
    return False


def log_of_factors(expr) -> sp.Expr:
    """``sum_k log a_k`` over the factors of the product ``expr`` (each must be
    :func:`nonnegative`), one ``log`` per factor as written (no simplification)."""
    factors = sp.Mul.make_args(sp.sympify(expr))
    bad = [a for a in factors if not nonnegative(a)]
    if bad:
        raise ArgumentError(f"expr: the log transform needs non-negative factors, got {bad[0]}")
    return sp.Add(*(sp.log(a, evaluate=False) for a in factors), evaluate=False)


def log_forms(forms):
    """:func:`log_of_factors` of each equivalent form (a tuple stays a tuple)."""
    if isinstance(forms, tuple | list):
        return tuple(log_of_factors(f) for f in forms)
    return log_of_factors(forms)


def _exp_side(v: float, upper: bool) -> float:
    if math.isinf(v):  # no witness (-inf) or an empty region (both sides -inf) stay as they are
        return v
    e = elementary.exp(Interval(np.array([v]), np.array([v])))
    return float(e.hi[0]) if upper else float(e.lo[0])


def log_claim(upper: float) -> float:
    """A lower bound of ``log(upper)``, less a relative ``2**-45``: the claim on ``g`` that a
    recorded ``upper`` side of ``f`` stands for. The coarsening keeps the tree within it; the
    checker's own lower bound of ``log(upper)`` (arb) is above it by far more than the few ulps
    two correct enclosures may differ by, and below the engine's side of ``g`` (the recorded
    ``upper`` is widened by ``certify.SLACK = 2**-30`` relative, i.e. ``2**-30`` in ``g``)."""
    if not upper > 0:
        raise ArgumentError(f"upper: the log transform needs a positive upper side, got {upper}")
    if math.isinf(upper):
        return math.inf
    lg = float(elementary.log(Interval(np.array([upper]), np.array([upper]))).lo[0])
    return lg - abs(lg) * 2.0**-45


def from_transformed(b, transform: str):
    """The bracket of ``f`` from the engine's bracket ``b`` of ``g = log f``: both sides through
    ``exp`` rounded outward, the tree of ``g`` kept, the transform recorded."""
    if transform not in TRANSFORMS:
        raise ArgumentError(f"transform: must be one of {TRANSFORMS}, got {transform!r}")
    if b.kind != "sup":
        raise ArgumentError("transform: the log transform is for a sup (log 0 = -inf)")
    lower = _exp_side(b.lower, upper=False)
    upper = _exp_side(b.upper, upper=True)
    note = f"bounded through g = log f (gap in g {b.upper - b.lower:.3g})"
    return dataclasses.replace(b, lower=min(lower, upper), upper=upper, transform=transform,
                               message=f"{b.message}; {note}" if b.message else note)
