"""HC4-revise constraint propagation over the SymPy expression DAG (vectorized over boxes).

A :class:`Contractor` is compiled once from SymPy expressions ``e_1, ..., e_m`` over the box
dimensions (the same expressions the interval evaluators are generated from). Called on a batch
of boxes with a range ``[a_k, b_k]`` per expression (per box), it narrows every box to a
sub-box that still contains every point of the box where all the ``e_k`` lie in their ranges:

1. the forward pass encloses every node of the DAG on the box (outward rounded,
   :mod:`canav_verify.intervals.arith`);
2. each root is intersected with its range;
3. the backward pass, from the roots to the leaves, narrows each child to what is consistent
   with its parent (:mod:`canav_verify.intervals.backward`: inverses of +, *, 1/x, x**n, sqrt,
   abs, max, min; the model's unit-vector nodes and anything else are forward only);
4. the narrowed leaves are the new box; a few rounds, or until nothing moves.

A node that becomes empty empties its box: the box holds no point satisfying the constraints.
Every step only drops points that violate some constraint, so the contraction is sound whatever
the number of rounds. :func:`relations` turns a region's constraint (an ``And`` of relationals)
into such ranges; the engine adds the objective cut ``f >= incumbent`` (sup) or ``f <= incumbent``
(inf) as one more expression whose range changes with the incumbent.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import sympy as sp
from sympy.logic.boolalg import to_nnf

from canav_verify.intervals import backward as bw
from canav_verify.intervals.arith import Interval, _make, iabs, imax, imin, intersect, pow_int
from canav_verify.intervals.arith import sqr as isqr
from canav_verify.intervals.arith import sqrt as isqrt
from canav_verify.intervals.constants import double_enclosure, exact_values
from canav_verify.intervals.printer import interval_lambdify
from canav_verify.intervals.special import unit_x, unit_y
from canav_verify.symbolic.functions import UnitX, UnitY

__all__ = ["Contractor", "relations"]

_INF = math.inf


def relations(constraint) -> list[tuple[sp.Expr, float, float]]:
    """The conjuncts of ``constraint`` usable by a contractor, as ``(e, a, b)``: ``a <= e <= b``.

    ``lhs >= rhs`` and ``lhs > rhs`` give ``(lhs - rhs, 0, inf)`` (a strict inequality by its
    closure: a contraction keeps a superset), ``<`` and ``<=`` give ``(rhs - lhs, 0, inf)``,
    ``Eq`` gives ``(lhs - rhs, 0, 0)``. Disjunctions and negated equalities are left out
    (dropping a conjunct only weakens the contraction).
    """
    c = to_nnf(sp.sympify(constraint), simplify=False)
    parts = c.args if isinstance(c, sp.And) else (c,)
    out = []
    for r in parts:
        if isinstance(r, sp.GreaterThan | sp.StrictGreaterThan):
            out.append((r.lhs - r.rhs, 0.0, _INF))
        elif isinstance(r, sp.LessThan | sp.StrictLessThan):
            out.append((r.rhs - r.lhs, 0.0, _INF))
        elif isinstance(r, sp.Equality):
            out.append((r.lhs - r.rhs, 0.0, 0.0))
    return out


class _Dag:
    """The expression DAG: nodes ``(op, children, payload)`` in topological order."""

    def __init__(self, symbols: Sequence[sp.Symbol]):
        self.symbols = tuple(symbols)
        self.index = {s: k for k, s in enumerate(self.symbols)}
        self.nodes: list[tuple] = []
        self.memo: dict = {}

    def add(self, key, op, children=(), payload=None) -> int:
        if key in self.memo:
            return self.memo[key]
        self.nodes.append((op, tuple(children), payload))
        self.memo[key] = k = len(self.nodes) - 1
        return k

    def const(self, value) -> int:
        ends = [double_enclosure(q) for q in exact_values(value, name="constant")]
        lo, hi = min(e[0] for e in ends), max(e[1] for e in ends)
        return self.add(("const", lo, hi), "const", (), (lo, hi))

    def opaque(self, e) -> int:
        """A node enclosed by the interval printer, without backward narrowing."""
        fn = interval_lambdify(list(self.symbols), [e])
        return self.add(e, "opaque", (), fn)

    def node(self, e) -> int:
        if e in self.memo:
            return self.memo[e]
        if isinstance(e, sp.Symbol):
            return self.add(e, "var", (), self.index[e])
        if isinstance(e, sp.Number):
            return self.const(e)
        if isinstance(e, sp.Add):
            return self.add(e, "add", [self.node(a) for a in e.args])
        if isinstance(e, sp.Mul):
            return self.add(e, "mul", [self.node(a) for a in e.args])
        if isinstance(e, sp.Pow):
            return self.power(e)
        if isinstance(e, sp.Abs):
            return self.add(e, "abs", [self.node(e.args[0])])
        if isinstance(e, sp.Max | sp.Min):
            op = "max" if isinstance(e, sp.Max) else "min"
            k = self.node(e.args[-1])
            for a in reversed(e.args[:-1]):
                k = self.add((op, self.node(a), k), op, [self.node(a), k])
            self.memo[e] = k
            return k
        if isinstance(e, UnitX | UnitY):
            op = "unit_x" if isinstance(e, UnitX) else "unit_y"
            return self.add(e, op, [self.node(a) for a in e.args])
        return self.opaque(e)

    def power(self, e) -> int:
        base, exp = e.args
        if exp.is_Integer and int(exp) != 0:
            n = int(exp)
            b = self.node(base)
            p = b if abs(n) == 1 else self.add(("pow", b, abs(n)), "pow", [b], abs(n))
            k = p if n > 0 else self.add(("recip", p), "recip", [p])
            self.memo[e] = k
            return k
        q = int(exp.q) if exp.is_Rational else 0
        if q > 1 and q & (q - 1) == 0:  # p / 2**k: k square roots, then the integer power p
            p = int(exp.p)
            k = self.node(base)
            for _ in range(q.bit_length() - 1):
                k = self.add(("sqrt", k), "sqrt", [k])
            if abs(p) != 1:
                k = self.add(("pow", k, abs(p)), "pow", [k], abs(p))
            if p < 0:
                k = self.add(("recip", k), "recip", [k])
            self.memo[e] = k
            return k
        return self.opaque(e)


def _forward(op, args, payload, box, n):
    if op == "var":
        return box[payload]
    if op == "const":
        lo, hi = payload
        return _make(np.full(n, lo), np.full(n, hi))
    if op == "add":
        out = args[0]
        for a in args[1:]:
            out = out + a
        return out
    if op == "mul":
        out = args[0]
        for a in args[1:]:
            out = out * a
        return out
    if op == "pow":
        return isqr(args[0]) if payload == 2 else pow_int(args[0], payload)
    if op == "recip":
        return 1.0 / args[0]
    if op == "sqrt":
        return isqrt(args[0])
    if op == "abs":
        return iabs(args[0])
    if op == "max":
        return imax(args[0], args[1])
    if op == "min":
        return imin(args[0], args[1])
    if op == "unit_x":
        return unit_x(args[0], args[1])
    if op == "unit_y":
        return unit_y(args[0], args[1])
    (out,) = payload(*box)  # opaque
    return _make(np.broadcast_to(out.lo, (n,)), np.broadcast_to(out.hi, (n,)))


def _backward(op, z, args, payload) -> list | None:
    """Narrowed children of a node whose value is known to lie in ``z`` (None: no inverse)."""
    if op == "add":
        return bw.add_inv(z, args)
    if op == "mul":
        return bw.mul_inv(z, args)
    if op == "pow":
        return [bw.pow_inv(z, args[0], payload)]
    if op == "recip":
        return [bw.recip_inv(z, args[0])]
    if op == "sqrt":
        return [bw.sqrt_inv(z, args[0])]
    if op == "abs":
        return [bw.abs_inv(z, args[0])]
    if op == "max":
        return list(bw.max_inv(z, args[0], args[1]))
    if op == "min":
        return list(bw.min_inv(z, args[0], args[1]))
    return None


class Contractor:
    """HC4-revise contractor for ``a_k <= e_k <= b_k`` over boxes (see the module docstring).

    Parameters
    ----------
    symbols : sequence of sympy.Symbol
        The box dimensions, in order.
    exprs : sequence of sympy.Expr
        The constrained expressions; their ranges are given per call.
    """

    def __init__(self, symbols: Sequence[sp.Symbol], exprs: Sequence[sp.Expr]):
        self.dag = _Dag(symbols)
        self.roots = [self.dag.node(sp.sympify(e)) for e in exprs]
        self.exprs = tuple(exprs)
        self.nodes = tuple(self.dag.nodes)
        self.vars = [(k, node[2]) for k, node in enumerate(self.nodes) if node[0] == "var"]

    def __call__(self, lo, hi, ranges, *, rounds: int = 3, min_gain: float = 0.0):
        """Contract the boxes ``[lo, hi]`` (shape ``(n, d)``).

        Parameters
        ----------
        lo, hi : numpy.ndarray
        ranges : sequence of (a, b)
            One pair per expression: floats or arrays of shape ``(n,)`` (``-inf``/``inf`` for
            an unconstrained side).
        rounds : int, keyword-only
            At most this many forward-backward rounds.
        min_gain : float, keyword-only
            Stop early when no side of any live box shrank by more than this fraction of its
            width in the last round.

        Returns
        -------
        lo, hi : numpy.ndarray
            The contracted boxes (rows of emptied boxes are left as they were).
        empty : numpy.ndarray of bool
            Boxes proved to hold no point satisfying the constraints.
        """
        lo = np.array(lo, dtype=np.float64)
        hi = np.array(hi, dtype=np.float64)
        n, d = lo.shape
        empty = np.zeros(n, dtype=bool)
        with np.errstate(all="ignore"):
            for _ in range(rounds):
                box = [_make(lo[:, j], hi[:, j]) for j in range(d)]
                vals = self._pass(box, ranges, n, empty)
                new_lo, new_hi = lo.copy(), hi.copy()
                for k, j in self.vars:
                    v = vals[k]
                    new_lo[:, j] = np.where(empty, lo[:, j], np.maximum(lo[:, j], v.lo))
                    new_hi[:, j] = np.where(empty, hi[:, j], np.minimum(hi[:, j], v.hi))
                w = hi - lo
                gain = np.where(w > 0, ((new_lo - lo) + (hi - new_hi)) / np.where(w > 0, w, 1),
                                0.0)
                lo, hi = new_lo, new_hi
                live = ~empty
                if not live.any() or not (gain[live] > min_gain).any():
                    break
        return lo, hi, empty

    def _pass(self, box, ranges, n, empty) -> list:
        nodes = self.nodes
        vals: list = [None] * len(nodes)
        for k, (op, ch, payload) in enumerate(nodes):
            vals[k] = _forward(op, [vals[c] for c in ch], payload, box, n)
        touched = np.zeros(len(nodes), dtype=bool)
        for r, (a, b) in zip(self.roots, ranges, strict=True):
            target = _make(np.broadcast_to(np.asarray(a, np.float64), (n,)),
                           np.broadcast_to(np.asarray(b, np.float64), (n,)))
            vals[r] = self._narrow(vals[r], target, empty)
            touched[r] = True
        for k in range(len(nodes) - 1, -1, -1):
            op, ch, payload = nodes[k]
            if not touched[k] or not ch:
                continue
            new = _backward(op, vals[k], [vals[c] for c in ch], payload)
            if new is None:
                continue
            for c, v in zip(ch, new, strict=True):
                vals[c] = self._narrow(vals[c], v, empty)
                touched[c] = True
        return vals

    @staticmethod
    def _narrow(old: Interval, cand: Interval, empty: np.ndarray) -> Interval:
        """``old`` intersected with ``cand``; elements that become empty empty their box (and
        keep ``old``, so later arithmetic stays well defined)."""
        new = intersect(old, cand)
        dead = ~(new.lo <= new.hi)
        if dead.any():
            empty |= dead
            new = _make(np.where(dead, old.lo, new.lo), np.where(dead, old.hi, new.hi))
        return new


_CACHE: dict = {}
_CACHE_SIZE = 256
_ROUNDS = 2  # forward-backward rounds per contraction step of the engine
_MIN_GAIN = 0.01  # ... and fewer when no side shrank by more than 1 %


def box_contractor(region, forms=(), kind: str = "sup"):
    """The engine's contraction step for ``region`` and an objective ``forms`` (may be empty).

    Returns ``contract(lo, hi, inc, inside) -> (lo, hi, empty)``: the region's relational
    conjuncts (:func:`relations`) on the boxes not already certainly inside, and the objective
    cut on every form, ``f >= inc`` for a sup and ``f <= -inc`` for an inf (``inc`` is the
    incumbent of ``g = f`` or ``g = -f``; ``-inf``: no cut). Compiled contractors are cached by
    the expressions (SymPy hashes) and the dimensions.
    """
    rels = relations(region.constraint)
    exprs = tuple(e for e, _, _ in rels) + tuple(forms)
    key = (tuple(region.symbols), exprs)
    C = _CACHE.get(key)
    if C is None:
        if len(_CACHE) >= _CACHE_SIZE:
            _CACHE.clear()
        C = _CACHE[key] = Contractor(region.symbols, exprs)
    bounds = [(a, b) for _, a, b in rels]
    n_forms = len(tuple(forms))

    def contract(lo, hi, inc, inside):
        if not rels and (n_forms == 0 or inc == -_INF):
            return lo, hi, np.zeros(len(lo), dtype=bool)
        free = np.asarray(inside, dtype=bool)
        ranges = [(np.where(free, -_INF, a), np.where(free, _INF, b)) for a, b in bounds]
        cut = (inc, _INF) if kind == "sup" else (-_INF, -inc)
        ranges += [cut] * n_forms
        return C(lo, hi, ranges, rounds=_ROUNDS, min_gain=_MIN_GAIN)

    return contract
