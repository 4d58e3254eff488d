"""The checker's vectorised HC4 in directed rounding: contraction records re-proved in batches.

A contraction record says that the part ``B - B'`` of a box ``B`` removed by the engine's HC4
holds no point that matters (:mod:`.contract`). :func:`contract_boxes` re-proves such claims for
a batch of boxes at once, in the checker's own arithmetic (:mod:`.directed`: every lower end
computed with the FPU rounding toward -inf, every upper end toward +inf, the mode set per numpy
operation by :mod:`.fpu_mode`), over its own DAG of the SymPy expressions:

1. the forward pass encloses every node on the box (:class:`.directed.Batch` operations);
2. each root is intersected with its range (``lo <= e <= hi``);
3. the backward pass, from the roots to the leaves, narrows each child to what its parent
   allows: ``x + y``, ``x y`` (divided by the other factor unless both it and the parent hold
   0), ``-x``, ``1/x``, ``x**n`` (a root that is verified by directed powers, never trusted
   from libm), ``sqrt``, ``abs``, ``max``, ``min``; unit vectors and every other node (log, exp,
   Heaviside, ...) are forward only;
4. the narrowed variables are the new box; a few rounds, or until nothing moves.

Every inverse is rounded outward, a NaN end (``inf - inf``) never narrows anything, and a node
whose enclosure meets no value of its range empties the box. So every point of the box that
satisfies all the constraints stays in the result: a box that comes out empty holds no such
point. Sums and products are binary chains over SymPy's argument order, a sum's or product's
number coefficient one more (constant) child; a relational conjunct's number term is moved to
its bound (rounded outward, a weaker constraint), so that the rest is the same SymPy node as in
the objective and one narrowing serves both.

Trusted base: the SymPy expressions (the model), IEEE correctly rounded ``+ - * / sqrt`` under
the rounding mode the self-test of :mod:`.fpu_mode` proves effective, :mod:`.directed`'s
forward rules, and this module's inverse rules. Nothing here imports the engine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import sympy as sp
from sympy.logic.boolalg import to_nnf

from canav_verify.checker import directed as dr
from canav_verify.checker import directed_runtime as rt
from canav_verify.checker.arb_code import arb_code
from canav_verify.checker.contract import _exact_values
from canav_verify.errors import ArgumentError
from canav_verify.symbolic.functions import UnitX, UnitY

__all__ = ["DirectedHC4", "conjuncts", "contract_boxes"]

_INF = math.inf
ROUNDS = 6
"""Forward-backward rounds at most (fewer when no box side moved)."""


def _number(e) -> tuple[float, float]:
    """The outward double enclosure of a SymPy number (every value it may stand for)."""
    ends = [dr._enclose(q) for q in _exact_values(e)]
    return min(a for a, _ in ends), max(b for _, b in ends)


def conjuncts(constraint) -> list[tuple[sp.Expr, float, float]]:
    """``(expr, lo, hi)``, ``lo <= expr <= hi`` (``-inf``/``inf``: no bound) per relational
    conjunct of ``constraint`` (a strict one by its closure; disjunctions are left out, which
    only weakens the contraction); a number term moved to the bounds, rounded outward."""
    c = to_nnf(sp.sympify(constraint), simplify=False)
    out = []
    for r in (c.args if isinstance(c, sp.And) else (c,)):
        if isinstance(r, sp.GreaterThan | sp.StrictGreaterThan):
            lower, upper = True, False
        elif isinstance(r, sp.LessThan | sp.StrictLessThan):
            lower, upper = False, True
        elif isinstance(r, sp.Equality):
            lower = upper = True
        else:
            continue
        e = r.lhs - r.rhs
        k, rest = e.as_coeff_Add()
        if k == 0 or not rest.free_symbols:
            k, rest = sp.S.Zero, e
        m_lo, m_hi = _number(-k)  # 0 <= k + rest  <=>  -k <= rest
        out.append((rest, m_lo if lower else -_INF, m_hi if upper else _INF))
    return out


# ---- the DAG -----------------------------------------------------------------------------------
class _Dag:
    """Nodes ``(op, children, payload)`` in topological order (children first)."""

    def __init__(self, symbols):
        self.symbols = tuple(symbols)
        self.index = {s: k for k, s in enumerate(self.symbols)}
        self.nodes: list[tuple] = []
        self.memo: dict = {}

    def add(self, key, op, children=(), payload=None) -> int:
        k = self.memo.get(key)
        if k is None:
            self.nodes.append((op, tuple(children), payload))
            k = self.memo[key] = len(self.nodes) - 1
        return k

    def chain(self, op, ks) -> int:
        k = ks[0]
        for j in ks[1:]:
            k = self.add((op, k, j), op, (k, j))
        return k

    def node(self, e) -> int:
        k = self.memo.get(e)
        if k is not None:
            return k
        if isinstance(e, sp.Symbol):
            k = self.add(e, "var", (), self.index[e])
        elif isinstance(e, sp.Number):
            k = self.add(("const", *_number(e)), "const", (), _number(e))
        elif isinstance(e, sp.Add | sp.Mul):
            k = self._linear(e)
        elif isinstance(e, sp.Pow):
            k = self._power(e)
        elif isinstance(e, sp.Abs):
            k = self.add(e, "abs", (self.node(e.args[0]),))
        elif isinstance(e, sp.Max | sp.Min):
            op = "max" if isinstance(e, sp.Max) else "min"
            k = self.chain(op, [self.node(a) for a in e.args])
        elif isinstance(e, UnitX | UnitY):
            k = self.add(e, "unit_x" if isinstance(e, UnitX) else "unit_y",
                         tuple(self.node(a) for a in e.args))
        else:  # forward only, through the checker's printer in the directed arithmetic
            k = self.add(e, "opaque", (), e)
        self.memo[e] = k
        return k

    def _linear(self, e) -> int:
        add = isinstance(e, sp.Add)
        coeff, rest = e.as_coeff_Add() if add else e.as_coeff_Mul()
        terms = rest.args if isinstance(rest, type(e)) else (rest,)
        op = "add" if add else "mul"
        k = self.chain(op, [self.node(a) for a in terms])
        if coeff == (0 if add else 1):
            return k
        if not add and coeff == -1:
            return self.add(("neg", k), "neg", (k,))
        c = self.node(coeff)
        return self.add((op, c, k), op, (c, k))

    def _power(self, e) -> int:
        base, n = e.args
        q = int(n.q) if n.is_Rational else 0
        if not (n.is_Rational and n != 0 and q & (q - 1) == 0):
            return self.add(e, "opaque", (), e)
        k = self.node(base)
        for _ in range(q.bit_length() - 1):  # p / 2**j: j square roots, then the power p
            k = self.add(("sqrt", k), "sqrt", (k,))
        p = abs(int(n.p))
        if p != 1:
            k = self.add(("pow", k, p), "pow", (k,), p)
        return k if n > 0 else self.add(("recip", k), "recip", (k,))


# ---- interval helpers (end arrays of one batch) ----------------------------------------------
def _b(v) -> dr.Batch:
    return dr.Batch(v[0], v[1])


def _whole(shape):
    return np.full(shape, -_INF), np.full(shape, _INF)


def _root(v, n: int, up: bool):
    """A bound of ``v**(1/n)`` for ``v >= 0``: below it (``up`` False) or above it, verified by
    the ``n``-th power in directed rounding (the libm guess is stepped until the power
    certifies it; unverified: 0 or inf, which narrows nothing)."""
    with np.errstate(all="ignore"):
        g = np.sqrt(v) if n == 2 else np.power(v, 1.0 / n)
    g = np.where(np.isnan(g), _INF if up else 0.0, g)
    for _ in range(8):
        p = dr._power(g, n, dr._D if up else dr._U)
        bad = (p < v) if up else (p > v)
        bad &= np.isfinite(g)
        if not bad.any():
            return g
        g = np.where(bad, np.nextafter(g, _INF if up else -_INF), g)
    p = dr._power(g, n, dr._D if up else dr._U)
    return np.where((p < v) if up else (p > v), _INF if up else 0.0, g)


def _signed_root(v, n: int, up: bool):
    """``sign(v) |v|**(1/n)`` (odd ``n``) bounded from below or above."""
    pos = _root(np.maximum(v, 0.0), n, up)
    neg = -_root(np.maximum(-v, 0.0), n, not up)
    return np.where(v >= 0, pos, neg)


def _branches(z, x):
    """``x`` narrowed to ``{t : |t| in z}`` (the hull of the branches it meets), with the
    rows where no branch meets ``x``."""
    zl, zh = np.maximum(z[0], 0.0), z[1]
    xl, xh = x
    pl, ph = np.maximum(xl, zl), np.minimum(xh, zh)
    nl, nh = np.maximum(xl, -zh), np.minimum(xh, -zl)
    p_ok, n_ok = pl <= ph, nl <= nh
    lo = np.where(n_ok, nl, pl)
    hi = np.where(p_ok, ph, nh)
    return (lo, hi), ~(p_ok | n_ok) | (zh < 0)


# ---- the contractor ---------------------------------------------------------------------------
class DirectedHC4:
    """HC4-revise over SymPy expressions in directed rounding (see the module docstring).

    Parameters
    ----------
    symbols : sequence of sympy.Symbol
        The box dimensions, in order.
    exprs : sequence of sympy.Expr
        The constrained expressions; their ranges are given per call.
    """

    def __init__(self, symbols, exprs):
        self.dag = _Dag(symbols)
        self.roots = [self.dag.node(sp.sympify(e)) for e in exprs]
        self.nodes = tuple(self.dag.nodes)
        self._opaque: dict = {}

    def _forward(self, X, n):
        vals = []
        for op, ch, payload in self.nodes:
            if op == "var":
                v = X[payload]
            elif op == "const":
                v = (np.full(n, payload[0]), np.full(n, payload[1]))
            elif op == "opaque":
                v = self._opaque_value(payload, X, n)
            else:
                a = [_b(vals[c]) for c in ch]
                r = _FORWARD[op](a, payload)
                v = (np.broadcast_to(r.lo, (n,)), np.broadcast_to(r.hi, (n,)))
            vals.append(v)
        return vals

    def _opaque_value(self, e, X, n):
        fn = self._opaque.get(e)
        if fn is None:
            fn = self._opaque[e] = arb_code(list(self.dag.symbols), [e], name="opaque")
        try:
            (r,) = fn.directed(*(_b(x) for x in X))
        except dr.Unsupported:
            return _whole(n)
        return np.broadcast_to(r.lo, (n,)), np.broadcast_to(r.hi, (n,))

    def __call__(self, lo, hi, ranges, *, rounds: int = ROUNDS):
        """Contract the boxes ``[lo, hi]`` (shape ``(n, d)``) under ``a_k <= e_k <= b_k``.

        Parameters
        ----------
        lo, hi : numpy.ndarray
        ranges : sequence of (a, b)
            One pair per expression: floats or arrays of shape ``(n,)``.
        rounds : int, keyword-only

        Returns
        -------
        lo, hi : numpy.ndarray
            The contracted boxes (rows of emptied boxes are meaningless).
        empty : numpy.ndarray of bool
            Boxes proved to hold no point that satisfies every constraint.
        """
        lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
        n, d = lo.shape
        X = [(lo[:, j].copy(), hi[:, j].copy()) for j in range(d)]
        empty = np.isnan(lo).any(axis=1) | np.isnan(hi).any(axis=1) | (lo > hi).any(axis=1)
        if empty.any():
            raise ArgumentError("lo, hi: boxes must be non-empty and free of NaN")
        with np.errstate(all="ignore"):
            for _ in range(rounds):
                new = self._round(X, ranges, n, empty)
                moved = any(np.any((a != u[0]) | (b != u[1])) for (a, b), u in zip(new, X,
                                                                                 strict=True))
                X = new
                if empty.all() or not moved:
                    break
        return (np.stack([x[0] for x in X], axis=1), np.stack([x[1] for x in X], axis=1),
                empty)

    def _round(self, X, ranges, n, empty):
        vals = self._forward(X, n)
        nar = list(vals)

        def narrow(k, cand):
            old = nar[k]
            cl, ch_ = cand
            cl = np.where(np.isnan(cl), -_INF, cl)  # a NaN end narrows nothing
            ch_ = np.where(np.isnan(ch_), _INF, ch_)
            nl, nh = np.maximum(old[0], cl), np.minimum(old[1], ch_)
            np.logical_or(empty, nl > nh, out=empty)
            nar[k] = (nl, nh)

        for r, (a, b) in zip(self.roots, ranges, strict=True):
            narrow(r, (np.broadcast_to(np.asarray(a, np.float64), (n,)),
                       np.broadcast_to(np.asarray(b, np.float64), (n,))))
        for k in range(len(self.nodes) - 1, -1, -1):
            op, ch, payload = self.nodes[k]
            inv = _BACKWARD.get(op)
            if inv is None:
                continue
            for c, cand in inv(nar[k], [nar[c] for c in ch], payload, empty):
                if cand is not None:
                    narrow(ch[c], cand)
        out = []
        for j, x in enumerate(X):
            k = self.dag.memo.get(self.dag.symbols[j])
            out.append(x if k is None else nar[k])
        return out


_FORWARD = {
    "add": lambda a, p: a[0] + a[1],
    "mul": lambda a, p: a[0] * a[1],
    "neg": lambda a, p: -a[0],
    "pow": lambda a, p: a[0].sqr() if p == 2 else a[0].pow(p),
    "recip": lambda a, p: dr.const(1) / a[0],
    "sqrt": lambda a, p: a[0].sqrt(),
    "abs": lambda a, p: abs(a[0]),
    "max": lambda a, p: a[0].max(a[1]),
    "min": lambda a, p: a[0].min(a[1]),
    "unit_x": lambda a, p: rt._unit_x(a[0], a[1]),
    "unit_y": lambda a, p: rt._unit_y(a[0], a[1]),
}


def _ends(b: dr.Batch):
    return b.lo, b.hi


def _has0(v):
    return (v[0] <= 0) & (v[1] >= 0)


def _inv_add(z, xs, p, empty):
    x, y = xs
    cx = _ends(_b(z) - _b(y))
    yield 0, cx
    x = (np.maximum(x[0], cx[0]), np.minimum(x[1], cx[1]))
    yield 1, _ends(_b(z) - _b(x))


def _quotient(z, y):
    """``z / y`` as the set of ``x`` with ``x y`` in ``z``: the whole line where both hold 0
    (``0 y = 0`` for every ``x``)."""
    q = _ends(_b(z) / _b(y))
    both = _has0(z) & _has0(y)
    return np.where(both, -_INF, q[0]), np.where(both, _INF, q[1])


def _inv_mul(z, xs, p, empty):
    x, y = xs
    cx = _quotient(z, y)
    yield 0, cx
    x = (np.maximum(x[0], cx[0]), np.minimum(x[1], cx[1]))
    yield 1, _quotient(z, x)


def _inv_neg(z, xs, p, empty):
    yield 0, (-z[1], -z[0])


def _inv_pow(z, xs, n, empty):
    (x,) = xs
    if n % 2:
        yield 0, (_signed_root(z[0], n, False), _signed_root(z[1], n, True))
        return
    r = (_root(np.maximum(z[0], 0.0), n, False), _root(np.maximum(z[1], 0.0), n, True))
    cand, none = _branches(r, x)
    empty |= none | (z[1] < 0)
    yield 0, cand


def _inv_recip(z, xs, p, empty):
    yield 0, _ends(dr.const(1) / _b(z))  # 1/x = z: x = 1/z (half-lines where z touches 0)


def _inv_sqrt(z, xs, p, empty):
    empty |= z[1] < 0  # a square root is >= 0 where it is defined
    zl = np.maximum(z[0], 0.0)
    with dr._D:
        lo = zl * zl
    with dr._U:
        hi = z[1] * z[1]
    yield 0, (lo, np.where(np.isnan(hi), _INF, hi))


def _inv_abs(z, xs, p, empty):
    cand, none = _branches(z, xs[0])
    empty |= none
    yield 0, cand


def _inv_max(z, xs, p, empty, sign=1):
    a, b = xs
    # max: both <= z.hi; one certainly below z.lo makes the other the max (min: mirror)
    for i, (x, other) in enumerate(((a, b), (b, a))):
        if sign == 1:
            cap = (x[0], np.minimum(x[1], z[1]))
            sole = other[1] < z[0]
        else:
            cap = (np.maximum(x[0], z[0]), x[1])
            sole = other[0] > z[1]
        yield i, (np.where(sole, np.maximum(cap[0], z[0]), cap[0]),
                  np.where(sole, np.minimum(cap[1], z[1]), cap[1]))


def _inv_min(z, xs, p, empty):
    yield from _inv_max(z, xs, p, empty, sign=-1)


_BACKWARD = {"add": _inv_add, "mul": _inv_mul, "neg": _inv_neg, "pow": _inv_pow,
             "recip": _inv_recip, "sqrt": _inv_sqrt, "abs": _inv_abs, "max": _inv_max,
             "min": _inv_min}


# ---- records --------------------------------------------------------------------------------
@dataclass(frozen=True)
class Contracted:
    """Outcome of :func:`contract_boxes`: which boxes were proved empty and which landed
    inside their target boxes."""

    empty: np.ndarray
    inside: np.ndarray


def contract_boxes(hc4: DirectedHC4, ranges, lo, hi, target_lo=None, target_hi=None,
                   chunk: int = 8192) -> Contracted:
    """Contract ``[lo, hi]`` with ``hc4`` under ``ranges`` (constant per expression), in
    chunks; with targets, also say which results lie inside ``[target_lo, target_hi]``."""
    m = len(lo)
    empty, inside = np.zeros(m, bool), np.zeros(m, bool)
    for a in range(0, m, chunk):
        b = min(a + chunk, m)
        clo, chi, e = hc4(lo[a:b], hi[a:b], ranges)
        empty[a:b] = e
        if target_lo is not None:
            inside[a:b] = ~e & (clo >= target_lo[a:b]).all(axis=1) & \
                (chi <= target_hi[a:b]).all(axis=1)
    return Contracted(empty, inside)
