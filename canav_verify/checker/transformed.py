"""The checker's side of a bracket bounded through a monotone transform (issues 16, 21).

A bracket with ``transform = "log"`` claims ``sup f <= U`` for a product ``f = prod_k a_k`` by a
tree that proves ``g = sum_k log a_k <= G`` on the region. The checker accepts it only when

* the quantity is a sup, and every factor of the checker's own expression of ``f`` (the
  condition's SymPy quantity, rebuilt from the model) is ``>= 0`` by its form: a positive
  number, ``Max`` with a positive number among its arguments (eq 13's ``Max(beta'_ij,
  epsilon)``), a square root or an even power. Then ``f = exp(g)`` wherever every factor is
  positive and ``f = 0 < U`` where one is 0 (``g = -inf``), so ``g <= log U`` everywhere gives
  ``f <= U``;
* ``g`` is built here, one ``log`` per factor as written (no SymPy simplification of
  ``log f`` is trusted), and the tree re-proves ``g <= G`` with ``G`` the arb lower bound of
  ``log U`` (rounded down to a double).

The engine's transform (:mod:`canav_verify.bounds.transform`) is not imported.
"""

from __future__ import annotations

import math

import sympy as sp
from flint import arb, ctx

__all__ = ["TransformError", "transformed"]


class TransformError(ValueError):
    """A transform the checker does not accept for this quantity."""


def _nonnegative(a) -> bool:
    if a.is_Number:
        return bool(a > 0)
    if isinstance(a, sp.Max):
        return any(t.is_Number and t > 0 for t in a.args)
    if isinstance(a, sp.Pow):
        return a.exp == sp.Rational(1, 2) or bool(a.exp.is_Integer and a.exp % 2 == 0)
    return False


def _log_of(expr) -> sp.Expr:
    factors = sp.Mul.make_args(expr)
    bad = [a for a in factors if not _nonnegative(a)]
    if bad:
        raise TransformError(f"the log transform needs factors >= 0 by their form; {bad[0]} "
                             "is not")
    return sp.Add(*(sp.log(a, evaluate=False) for a in factors), evaluate=False)


def _log_lower(upper: float) -> float:
    old = ctx.prec
    ctx.prec = 128
    try:
        v = arb(upper).log().lower()
    finally:
        ctx.prec = old
    return math.nextafter(float(v), -math.inf)  # float() rounds to nearest: one ulp down


def transformed(transform: str, kind: str, forms: list, upper: float) -> tuple[list, float]:
    """The forms of ``g`` and the claim ``G`` to replay the tree against.

    Parameters
    ----------
    transform : str
        The recorded transform (only ``"log"`` is known).
    kind : {"sup", "inf"}
    forms : list of sympy.Expr
        The checker's own forms of the quantity ``f``.
    upper : float
        The recorded sound (upper) side of ``f``.

    Raises
    ------
    TransformError
        An unknown transform, an inf, a factor not ``>= 0`` by its form, or ``upper <= 0``.
    """
    if transform != "log":
        raise TransformError(f"unknown transform {transform!r}")
    if kind != "sup":
        raise TransformError("the log transform is for a sup only")
    if not upper > 0:
        raise TransformError(f"a log-transformed upper side must be > 0, got {upper!r}")
    return [_log_of(f) for f in forms], _log_lower(upper)
