"""Outward-rounded vectorized interval arithmetic and the SymPy printers built on it.

* :mod:`~canav_verify.intervals.arith`: :class:`Interval` (float64 arrays ``lo``/``hi``, one ulp
  outward per operation), its primitives and the three-valued comparisons;
* :mod:`~canav_verify.intervals.truth`: :class:`Truth`, the three-valued answer;
* :mod:`~canav_verify.intervals.special`: Heaviside, Piecewise and unit-vector enclosures;
* :mod:`~canav_verify.intervals.printer`: SymPy -> interval code (the bound engine);
* :mod:`~canav_verify.intervals.arb_printer`: SymPy -> python-flint arb code (the checker).
"""

from canav_verify.intervals.arb_printer import (
    ArbFunction,
    ArbTruth,
    ArbTruthFunction,
    arb_lambdify,
    arb_truth_lambdify,
    box_to_arb,
)
from canav_verify.intervals.arith import (
    Interval,
    as_interval,
    const,
    eq,
    ge,
    gt,
    hull,
    iabs,
    imax,
    imin,
    intersect,
    le,
    lt,
    ne,
    pow_int,
    sqr,
    sqrt,
)
from canav_verify.intervals.printer import (
    IntervalFunction,
    TruthFunction,
    interval_lambdify,
    truth_lambdify,
)
from canav_verify.intervals.special import heaviside, piecewise, unit_x, unit_y
from canav_verify.intervals.truth import Truth

__all__ = [
    "ArbFunction",
    "ArbTruth",
    "ArbTruthFunction",
    "Interval",
    "IntervalFunction",
    "Truth",
    "TruthFunction",
    "arb_lambdify",
    "arb_truth_lambdify",
    "as_interval",
    "box_to_arb",
    "const",
    "eq",
    "ge",
    "gt",
    "heaviside",
    "hull",
    "iabs",
    "imax",
    "imin",
    "interval_lambdify",
    "intersect",
    "le",
    "lt",
    "ne",
    "piecewise",
    "pow_int",
    "sqr",
    "sqrt",
    "truth_lambdify",
    "unit_x",
    "unit_y",
]
