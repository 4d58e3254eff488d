"""HC4-revise constraint propagation over the SymPy expression DAG (vectorized over boxes).

A :class:`Contractor` is compiled once from SymPy expressions ``e_1, ..., e_m`` over the box
dimensions (the same expressions the interval evaluators are generated from). Called on a batch
of boxes with a range ``[a_k, b_k]`` per expression (per box), it narrows every box to a
sub-box that still contains every point of the box where all the ``e_k`` lie in their ranges:

1. the forward pass encloses every node of the DAG on the box (outward rounded);
2. each root is intersected with its range;
3. the backward pass, from the roots to the leaves, narrows each child to what is consistent
   with its parent (inverses of +, c + x, -x, c x, x y, 1/x, x**n, sqrt, abs, max, min; the
   model's unit-vector nodes and anything else are forward only);
4. the narrowed leaves are the new box; a few rounds, or until nothing moves.

The pass is generated straight-line Python over raw end arrays (one ``lo``/``hi`` array pair
per node, :mod:`canav_verify.intervals.raw`; rare nodes go through
:mod:`canav_verify.intervals.arith` and :mod:`canav_verify.intervals.backward`), so a call
costs the numpy operations and no per-node objects; the source is kept (``.source``). Sums and
products are binary chains; a constant term or factor that is a double is a shift or a scaling.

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

from canav_verify.intervals import _codegen, raw
from canav_verify.intervals import backward as bw
from canav_verify.intervals.arith import _make, pow_int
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


def _exact_double(value) -> float | None:
    """``value`` as a double when it is one exactly (else None)."""
    ends = [double_enclosure(q) for q in exact_values(value, name="constant")]
    lo, hi = min(e[0] for e in ends), max(e[1] for e in ends)
    return lo if lo == hi and math.isfinite(lo) else None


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

    def chain(self, op, ks) -> int:
        """A left fold of the binary ``op`` over the nodes ``ks``."""
        k = ks[0]
        for j in ks[1:]:
            k = self.add((op, k, j), op, [k, j])
        return k

    def node(self, e) -> int:
        if e in self.memo:
            return self.memo[e]
        if isinstance(e, sp.Symbol):
            return self.add(e, "var", (), self.index[e])
        if isinstance(e, sp.Number):
            return self.const(e)
        if isinstance(e, sp.Add):
            k = self.linear(e, *e.as_coeff_Add(), "add", "shift", 0.0)
        elif isinstance(e, sp.Mul):
            k = self.linear(e, *e.as_coeff_Mul(), "mul", "scale", 1.0)
        elif isinstance(e, sp.Pow):
            k = self.power(e)
        elif isinstance(e, sp.Abs):
            k = self.add(e, "abs", [self.node(e.args[0])])
        elif isinstance(e, sp.Max | sp.Min):
            op = "max" if isinstance(e, sp.Max) else "min"
            k = self.node(e.args[-1])
            for a in reversed(e.args[:-1]):
                k = self.add((op, self.node(a), k), op, [self.node(a), k])
        elif isinstance(e, UnitX | UnitY):
            op = "unit_x" if isinstance(e, UnitX) else "unit_y"
            k = self.add(e, op, [self.node(a) for a in e.args])
        else:
            k = self.opaque(e)
        self.memo[e] = k
        return k

    def linear(self, e, coeff, rest, op, with_double, neutral) -> int:
        """``coeff (op) rest`` of an Add or a Mul: a binary chain over the non-constant terms,
        then a shift/scaling by ``coeff`` when it is a double (a negation for ``-1``)."""
        terms = rest.args if isinstance(rest, type(e)) else (rest,)
        k = self.chain(op, [self.node(a) for a in terms])
        c = _exact_double(coeff)
        if c == neutral:
            return k
        if c is None:
            return self.add((op, self.const(coeff), k), op, [self.const(coeff), k])
        if op == "mul" and c == -1.0:
            return self.add(("neg", k), "neg", [k])
        return self.add((with_double, k, c), with_double, [k], c)

    def power(self, e) -> int:
        base, exp = e.args
        if exp.is_Integer and int(exp) != 0:
            n = int(exp)
            b = self.node(base)
            p = b if abs(n) == 1 else self.add(("pow", b, abs(n)), "pow", [b], abs(n))
            return p if n > 0 else self.add(("recip", p), "recip", [p])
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
            return k
        return self.opaque(e)


# ---- rare nodes through the Interval objects of arith/backward --------------------------------
def _wrap(fn, *ends):
    out = fn(*(_make(ends[i], ends[i + 1]) for i in range(0, len(ends), 2)))
    return out.lo, out.hi


def _pow_fwd(n):
    return lambda l, h: _wrap(lambda x: pow_int(x, n), l, h)


def _pow_bwd(n):
    return lambda zl, zh, xl, xh: _wrap(lambda z, x: bw.pow_inv(z, x, n), zl, zh, xl, xh)


def _recip(l, h):
    return _wrap(lambda x: 1.0 / x, l, h)


def _recip_inv(zl, zh, xl, xh):
    return _wrap(bw.recip_inv, zl, zh, xl, xh)


def _unit_x(al, ah, bl, bh):
    return _wrap(unit_x, al, ah, bl, bh)


def _unit_y(al, ah, bl, bh):
    return _wrap(unit_y, al, ah, bl, bh)


def _opaque(fn, box, n):
    (out,) = fn(*box)
    return np.broadcast_to(out.lo, (n,)), np.broadcast_to(out.hi, (n,))


_FORWARD = {"add": "raw.add", "mul": "raw.mul", "shift": "raw.shift", "scale": "raw.scale",
            "neg": "raw.neg", "sqrt": "raw.sqrt", "abs": "raw.iabs", "max": "raw.imax",
            "min": "raw.imin", "recip": "_recip", "unit_x": "_unit_x", "unit_y": "_unit_y"}
_BACKWARD = {"add": "raw.add_inv", "mul": "raw.mul_inv", "shift": "raw.shift_inv",
             "scale": "raw.scale_inv", "neg": "raw.neg_inv", "sqrt": "raw.sqrt_inv",
             "abs": "raw.iabs_inv", "max": "raw.imax_inv", "min": "raw.imin_inv",
             "recip": "_recip_inv"}


def _generate(nodes, roots, d: int):
    """Source and namespace of ``_pass(L, H, A, B, empty, n)``: one forward-backward round.

    ``L``, ``H``: the box's end columns; ``A``, ``B``: the ranges of the roots; ``empty`` is
    updated in place. Returns the narrowed end columns (the box's own where a dimension does
    not occur) and the forward enclosures of the roots (before their narrowing).
    """
    ns = {"raw": raw, "np": np, "_recip": _recip, "_recip_inv": _recip_inv,
          "_unit_x": _unit_x, "_unit_y": _unit_y, "_opaque": _opaque, "_make": _make}
    lines = []
    if any(op == "opaque" for op, _, _ in nodes):
        lines.append(f"box = [_make(L[j], H[j]) for j in range({d})]")
    var_of = {}
    for k, (op, ch, payload) in enumerate(nodes):
        args = ", ".join(f"l{c}, h{c}" for c in ch)
        if op == "var":
            var_of[payload] = k
            lines.append(f"l{k}, h{k} = L[{payload}], H[{payload}]")
        elif op == "const":
            lines.append(f"l{k}, h{k} = {payload[0]!r}, {payload[1]!r}")
        elif op in ("shift", "scale"):
            lines.append(f"l{k}, h{k} = {_FORWARD[op]}({args}, {payload!r})")
        elif op == "pow":
            if payload == 2:
                lines.append(f"l{k}, h{k} = raw.sqr({args})")
            else:
                ns[f"_pow{payload}"], ns[f"_pow{payload}_inv"] = (_pow_fwd(payload),
                                                                  _pow_bwd(payload))
                lines.append(f"l{k}, h{k} = _pow{payload}({args})")
        elif op == "opaque":
            ns[f"_fn{k}"] = payload
            lines.append(f"l{k}, h{k} = _opaque(_fn{k}, box, n)")
        else:
            lines.append(f"l{k}, h{k} = {_FORWARD[op]}({args})")
    lines.append(f"R = [{', '.join(f'(l{r}, h{r})' for r in roots)}]")  # before narrowing
    for i, r in enumerate(roots):
        lines.append(f"l{r}, h{r} = raw.narrow(l{r}, h{r}, A[{i}], B[{i}], empty)")
    live = set(roots)
    for k in range(len(nodes) - 1, -1, -1):
        op, ch, payload = nodes[k]
        if k not in live or not ch or op in ("unit_x", "unit_y"):
            continue
        if op == "pow":
            fn = "raw.sqr_inv" if payload == 2 else f"_pow{payload}_inv"
        else:
            fn = _BACKWARD[op]
        extra = f", {payload!r}" if op in ("shift", "scale") else ""
        child_args = "" if op in ("shift", "scale", "neg") else \
            ", " + ", ".join(f"l{c}, h{c}" for c in ch)
        cands = ", ".join(f"c{i}l, c{i}h" for i in range(len(ch)))
        lines.append(f"{cands} = {fn}(l{k}, h{k}{child_args}{extra})")
        for i, c in enumerate(ch):
            if nodes[c][0] == "const":
                continue
            live.add(c)
            lines.append(f"l{c}, h{c} = raw.narrow(l{c}, h{c}, c{i}l, c{i}h, empty)")
    outs = [f"(l{var_of[j]}, h{var_of[j]})" if j in var_of else f"(L[{j}], H[{j}])"
            for j in range(d)]
    lines.append(f"return [{', '.join(outs)}], R")
    src = "def _pass(L, H, A, B, empty, n):\n" + "".join(f"    {s}\n" for s in lines)
    return src, ns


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
        self.source, ns = _generate(self.nodes, self.roots, len(self.dag.symbols))
        self._pass = _codegen.compile_function(self.source, "_pass", ns, tag="contractor")

    def __call__(self, lo, hi, ranges, *, rounds: int = 3, min_gain: float = 0.0,
                 roots: bool = False):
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
        roots : bool, keyword-only
            Also return the forward enclosures of the expressions on the given boxes (the
            first round's, before any narrowing): a list of ``(lo, hi)`` arrays.

        Returns
        -------
        lo, hi : numpy.ndarray
            The contracted boxes (rows of emptied boxes are left as they were).
        empty : numpy.ndarray of bool
            Boxes proved to hold no point satisfying the constraints.
        enclosures : list, only with ``roots=True``
        """
        L = np.array(lo, dtype=np.float64).T.copy()  # one contiguous row per dimension
        H = np.array(hi, dtype=np.float64).T.copy()
        d, n = L.shape
        A = [np.broadcast_to(np.asarray(a, np.float64), (n,)) for a, _ in ranges]
        B = [np.broadcast_to(np.asarray(b, np.float64), (n,)) for _, b in ranges]
        empty = np.zeros(n, dtype=bool)
        first = None
        with np.errstate(all="ignore"):
            for _ in range(rounds):
                cols, R = self._pass(L, H, A, B, empty, n)
                if first is None:
                    first = [(np.broadcast_to(a, (n,)), np.broadcast_to(b, (n,))) for a, b in R]
                new_L = np.array([np.where(empty, L[j], c[0]) for j, c in enumerate(cols)])
                new_H = np.array([np.where(empty, H[j], c[1]) for j, c in enumerate(cols)])
                w = H - L
                gain = np.where(w > 0, ((new_L - L) + (H - new_H)) / np.where(w > 0, w, 1),
                                0.0)
                L, H = new_L, new_H
                live = ~empty
                if not live.any() or not (gain[:, live] > min_gain).any():
                    break
        if roots:
            return L.T.copy(), H.T.copy(), empty, first
        return L.T.copy(), H.T.copy(), empty


_CACHE: dict = {}
_CACHE_SIZE = 256
_ROUNDS = 2  # forward-backward rounds per contraction step of the engine
_MIN_GAIN = 0.01  # ... and fewer when no side shrank by more than 1 %


def box_contractor(region, forms=(), kind: str = "sup", *, rounds: int = _ROUNDS):
    """The engine's contraction step for ``region`` and an objective ``forms`` (may be empty).

    Returns ``contract(lo, hi, inc, inside) -> (lo, hi, empty)``: the region's relational
    conjuncts (:func:`relations`) on the boxes not already certainly inside, and the objective
    cut on every form, ``f >= inc`` for a sup and ``f <= -inc`` for an inf (``inc`` is the
    incumbent of ``g = f`` or ``g = -f``; ``-inf``: no cut), in at most ``rounds``
    forward-backward rounds. Compiled contractors are cached by the expressions (SymPy hashes)
    and the dimensions.

    When the conjuncts are the whole constraint (inequalities only, no ``Or``/``Not``/``Eq``),
    ``contract.classifies`` is True and ``contract(lo, hi, inc, inside, truth=True)`` returns
    ``(lo, hi, empty, yes, no)`` with the constraint's interval truth on the given boxes from
    the first forward pass (``yes``: every conjunct certainly holds, strictly; ``no``: one
    certainly fails), as :meth:`Region.classify` would; a box with ``no`` is also ``empty``
    unless it was given as inside.
    """
    rels = relations(region.constraint)
    c = to_nnf(sp.sympify(region.constraint), simplify=False)
    parts = c.args if isinstance(c, sp.And) else (c,)
    whole = bool(rels) and len(rels) == len(parts) and all(b == _INF for _, _, b in rels)
    exprs = tuple(e for e, _, _ in rels) + tuple(forms)
    key = (tuple(region.symbols), exprs)
    C = _CACHE.get(key)
    if C is None:
        if len(_CACHE) >= _CACHE_SIZE:
            _CACHE.clear()
        C = _CACHE[key] = Contractor(region.symbols, exprs)
    bounds = [(a, b) for _, a, b in rels]
    n_forms = len(tuple(forms))
    m = len(rels)

    def contract(lo, hi, inc, inside, truth=False):
        if not rels and (n_forms == 0 or inc == -_INF):
            return lo, hi, np.zeros(len(lo), dtype=bool)
        free = np.asarray(inside, dtype=bool)
        ranges = [(np.where(free, -_INF, a), np.where(free, _INF, b)) for a, b in bounds]
        cut = (inc, _INF) if kind == "sup" else (-_INF, -inc)
        ranges += [cut] * n_forms
        if not (truth and whole):
            return C(lo, hi, ranges, rounds=rounds, min_gain=_MIN_GAIN)
        nlo, nhi, empty, R = C(lo, hi, ranges, rounds=rounds, min_gain=_MIN_GAIN, roots=True)
        yes = np.ones(len(lo), dtype=bool)
        no = np.zeros(len(lo), dtype=bool)
        for (el, eh), (a, _) in zip(R[:m], bounds, strict=True):  # every b is +inf
            yes &= el > a
            no |= eh < a
        return nlo, nhi, empty, yes, no & ~yes

    contract.classifies = whole
    return contract
