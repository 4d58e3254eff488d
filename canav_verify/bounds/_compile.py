"""Float point evaluators for the witness search (never used for a sound side).

:func:`point_function` compiles SymPy expressions into a vectorized numpy function of a batch of
points; :func:`margin_function` turns a SymPy Boolean constraint into a continuous "margin"
(positive where the constraint holds, negative where it fails), which is what a local optimizer
can follow. Both only guide the search: every point they accept is re-checked with interval
arithmetic on the degenerate box ``[p, p]`` before it may serve as a witness.

The generated code (numpy, interval and truth evaluators) is cached per process by the symbols
and the expressions (SymPy's structural hashes), so quantities and runs over the same
expressions compile once.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import lru_cache

import numpy as np
import sympy as sp
from sympy.logic.boolalg import BooleanFalse, BooleanTrue, to_nnf

from canav_verify.errors import ArgumentError, CanavError
from canav_verify.intervals.arith import Interval
from canav_verify.intervals.printer import interval_lambdify, truth_lambdify
from canav_verify.symbolic.codegen import NUMPY_UNITS

__all__ = ["as_forms", "enclosure_evaluator", "interval_evaluator", "margin_function",
           "point_function", "truth_evaluator"]


def as_forms(f, symbols, *, name: str = "f") -> tuple:
    """Validate an objective: one SymPy expression, or a sequence of equivalent forms.

    Several forms of one function (e.g. a norm expanded with unit-vector dot products and the
    same norm from its components) have different interval dependency effects; the engine
    encloses every form and intersects the enclosures. The forms must be mathematically equal
    on the region (the symbolic layer's identity tests are what vouches for that).
    """
    items = tuple(f) if isinstance(f, list | tuple) else (f,)
    if not items:
        raise ArgumentError(f"{name}: give at least one expression")
    out = []
    for e in items:
        try:
            e = sp.sympify(e)
        except (sp.SympifyError, TypeError) as err:
            raise ArgumentError(f"{name}: not a SymPy expression: {e!r}") from err
        if not isinstance(e, sp.Expr):
            raise ArgumentError(f"{name}: expected a SymPy expression, got {e!r}")
        extra = e.free_symbols - set(symbols)
        if extra:
            raise ArgumentError(f"{name}: symbols {sorted(map(str, extra))} are not dimensions "
                                f"of the region {[str(s) for s in symbols]}")
        out.append(e)
    return tuple(out)


# ---- compiled code, cached by the expressions (SymPy hashes) and the symbols (issue 21) ------
_CACHE_SIZE = 512


@lru_cache(maxsize=_CACHE_SIZE)
def _numpy_code(symbols: tuple, exprs: tuple):
    return sp.lambdify(list(symbols), list(exprs), modules=[NUMPY_UNITS, "numpy"], cse=True,
                       docstring_limit=0)


@lru_cache(maxsize=_CACHE_SIZE)
def _interval_code(symbols: tuple, exprs: tuple):
    return interval_lambdify(list(symbols), list(exprs), cse=True)


@lru_cache(maxsize=_CACHE_SIZE)
def _truth_code(symbols: tuple, constraint):
    return truth_lambdify(list(symbols), [constraint])


def point_function(symbols: Sequence[sp.Symbol], exprs: Sequence[sp.Expr]) -> Callable:
    """Compile ``exprs`` into ``F(P) -> array (n, len(exprs))`` for points ``P`` of shape (n, d).

    Non-finite results (singularities) are returned as NaN, never as a warning.
    """
    exprs = [sp.sympify(e) for e in exprs]
    fn = _numpy_code(tuple(symbols), tuple(exprs))

    def F(P):
        P = np.atleast_2d(np.asarray(P, dtype=np.float64))
        n = P.shape[0]
        with np.errstate(all="ignore"):
            vals = fn(*P.T)
            out = np.empty((n, len(vals)))
            for k, v in enumerate(vals):
                out[:, k] = v  # broadcasts a constant
        bad = ~np.isfinite(out)
        if bad.any():
            out[bad] = np.nan
        return out

    return F


def _leaves_and_builder(expr, leaves: list):
    """Collect the margin expressions of the relational leaves; return a combiner closure."""
    if isinstance(expr, BooleanTrue):
        return lambda vals: np.inf
    if isinstance(expr, BooleanFalse):
        return lambda vals: -np.inf
    if isinstance(expr, sp.And | sp.Or):
        parts = [_leaves_and_builder(a, leaves) for a in expr.args]
        op = np.minimum if isinstance(expr, sp.And) else np.maximum

        def combine(vals, parts=parts, op=op):
            out = parts[0](vals)
            for p in parts[1:]:
                out = op(out, p(vals))
            return out

        return combine
    if isinstance(expr, sp.Not):
        inner = _leaves_and_builder(expr.args[0], leaves)
        return lambda vals: -inner(vals)
    if isinstance(expr, sp.core.relational.Relational):
        a, b = expr.lhs, expr.rhs
        if isinstance(expr, sp.StrictLessThan | sp.LessThan):
            m, sign = b - a, 1.0
        elif isinstance(expr, sp.StrictGreaterThan | sp.GreaterThan):
            m, sign = a - b, 1.0
        elif isinstance(expr, sp.Equality):
            m, sign = sp.Abs(a - b), -1.0
        elif isinstance(expr, sp.Unequality):
            m, sign = sp.Abs(a - b), 1.0
        else:  # pragma: no cover - every SymPy relational is one of the above
            raise ArgumentError(f"constraint: unsupported relational {expr}")
        k = len(leaves)
        leaves.append(m)
        return lambda vals, k=k, sign=sign: sign * vals[:, k]
    raise ArgumentError(f"constraint: expected relationals with And/Or/Not, got {expr}")


def margin_function(symbols: Sequence[sp.Symbol], constraint) -> Callable:
    """Compile a Boolean constraint into ``M(P) -> array (n,)``, ``> 0`` where it holds.

    ``a < b`` and ``a <= b`` give ``b - a``; ``And`` is the minimum, ``Or`` the maximum and
    ``Not`` the negation of the parts' margins; ``True`` is ``+inf``. NaN parts give NaN.
    """
    constraint = to_nnf(sp.sympify(constraint), simplify=False)
    leaves: list = []
    combine = _leaves_and_builder(constraint, leaves)
    F = point_function(symbols, leaves) if leaves else None

    def M(P):
        P = np.atleast_2d(np.asarray(P, dtype=np.float64))
        vals = F(P) if F is not None else np.empty((P.shape[0], 0))
        with np.errstate(invalid="ignore"):
            out = np.broadcast_to(np.asarray(combine(vals), dtype=np.float64),
                                  (P.shape[0],)).copy()
        if leaves:
            out[np.isnan(vals).any(axis=1)] = np.nan
        return out

    return M


# ---- sound evaluators (thin adapters over canav_verify.intervals) ----------------------------
def interval_evaluator(symbols: Sequence[sp.Symbol], exprs: Sequence[sp.Expr]) -> Callable:
    """Compile ``exprs`` into ``E(lo, hi) -> (LO, HI)``, arrays of shape ``(n, len(exprs))``.

    ``lo``/``hi`` are box corners of shape ``(n, d)``. The enclosures come from
    :func:`canav_verify.intervals.printer.interval_lambdify` (outward rounded); an element that
    could not be enclosed is the whole line ``[-inf, inf]``.
    """
    exprs = [sp.sympify(e) for e in exprs]
    fn = _interval_code(tuple(symbols), tuple(exprs))
    m = len(exprs)

    def E(lo, hi):
        lo = np.asarray(lo, dtype=np.float64)
        hi = np.asarray(hi, dtype=np.float64)
        n = lo.shape[0]
        args = [Interval(lo[:, i], hi[:, i]) for i in range(lo.shape[1])]
        outs = fn(*args)
        LO = np.empty((n, m))
        HI = np.empty((n, m))
        for k, iv in enumerate(outs):
            LO[:, k] = np.broadcast_to(iv.lo, (n,))
            HI[:, k] = np.broadcast_to(iv.hi, (n,))
        bad = np.isnan(LO) | np.isnan(HI)
        LO[bad], HI[bad] = -np.inf, np.inf
        return LO, HI

    E.source = getattr(fn, "source", "")
    return E


def enclosure_evaluator(symbols: Sequence[sp.Symbol], forms) -> Callable:
    """``E(lo, hi) -> (lo_f, hi_f)``, shape ``(n,)``: the intersection of the forms' enclosures.

    At a point (a box of zero width) where the forms' enclosures are disjoint (a singular
    point, where the forms follow different conventions) the result is the whole line.

    Raises
    ------
    CanavError
        When two forms have disjoint enclosures on a box of positive width (they cannot be
        equal).
    """
    forms = tuple(forms)
    E = interval_evaluator(symbols, forms)
    if len(forms) == 1:
        def one(lo, hi):
            LO, HI = E(lo, hi)
            return LO[:, 0], HI[:, 0]
        one.source = E.source
        return one

    def inter(lo, hi):
        LO, HI = E(lo, hi)
        a, b = LO.max(axis=1), HI.min(axis=1)
        bad = a > b
        if np.any(bad):
            # at a point of a singular set (a robot on the target: the unit vector of a zero
            # vector) the forms may follow different conventions: the objective has no value
            # there, so the point gets the whole line (never a witness). On a box of positive
            # width the forms share the values off the singular set: disjoint is an error.
            point = np.all(np.asarray(lo) == np.asarray(hi), axis=1)
            if np.any(bad & ~point):
                raise CanavError("the objective's forms have disjoint enclosures on a box: "
                                 "they are not equal")
            a, b = np.where(bad, -np.inf, a), np.where(bad, np.inf, b)
        return a, b

    inter.source = E.source
    return inter


def truth_evaluator(symbols: Sequence[sp.Symbol], constraint) -> Callable:
    """Compile a Boolean into ``T(lo, hi) -> (yes, no)`` bool arrays of shape ``(n,)``.

    ``yes``: certainly true on the whole box; ``no``: certainly false on the whole box.
    """
    constraint = sp.sympify(constraint)
    if constraint is sp.true:
        return lambda lo, hi: (np.ones(len(lo), bool), np.zeros(len(lo), bool))
    if constraint is sp.false:
        return lambda lo, hi: (np.zeros(len(lo), bool), np.ones(len(lo), bool))
    fn = _truth_code(tuple(symbols), constraint)

    def T(lo, hi):
        lo = np.asarray(lo, dtype=np.float64)
        hi = np.asarray(hi, dtype=np.float64)
        n = lo.shape[0]
        args = [Interval(lo[:, i], hi[:, i]) for i in range(lo.shape[1])]
        (t,) = fn(*args)
        yes = np.broadcast_to(t.yes, (n,)).copy()
        no = np.broadcast_to(t.no, (n,)).copy()
        return yes, no & ~yes

    return T
