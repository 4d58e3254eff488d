"""Independent re-proof of the contractions recorded in a proof tree (issue 21).

The engine narrows boxes by constraint propagation (HC4-revise over the expression DAG, in
vectorized float64 intervals with one ulp outward per operation). A proof tree records, for each
contracted box, the box as the split record creates it (``B``) and the contracted box (``B'``,
or "emptied"). The claim behind a contraction is that the removed part ``B - B'`` holds no point
that matters:

* for a ``"sup"`` tree with claim ``U``: no point of the region with ``f > U``;
* for an ``"inf"`` tree with claim ``L``: no point of the region with ``f < L``;
* for an ``"empty"`` tree: no point of the region.

This module re-proves it without the engine's code: it walks the SymPy expressions itself,
computes in arb (python-flint) with exact end points and outward rounding
(:class:`~canav_verify.checker.arb_endpoints.ArbInterval`), one box at a time. For each record
it contracts ``B`` under the region's relational conjuncts and the cut ``f >= U`` (``f <= L``)
at the *claim*, which is at least as strong as the engine's cut at its incumbent; the
contraction is accepted when the result is empty or lies inside ``B'``. Failing that, each slab
of ``B - B'`` is contracted on its own (bisected a few times if needed) and must come out empty.
Every step drops only points that violate a constraint, so an accepted record is a proof.

Trusted base of this check: SymPy's expression tree (the model), python-flint's arb operations,
:mod:`canav_verify.checker.arb_endpoints` (outward end points), this module's inverse rules, and
the proof tree's box arithmetic (split points as IEEE doubles).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
import sympy as sp
from flint import arb, ctx
from sympy.logic.boolalg import to_nnf

from canav_verify.checker import arb_endpoints as ai
from canav_verify.checker.arb_code import arb_code
from canav_verify.checker.arb_endpoints import ArbInterval, as_ai
from canav_verify.errors import CanavError
from canav_verify.symbolic.functions import UnitX, UnitY

__all__ = ["ContractionCheck", "check_contractions"]

_ROUNDS = 6
_SLAB_DEPTH = 3


@dataclass(frozen=True)
class ContractionCheck:
    """Outcome of :func:`check_contractions`.

    Attributes
    ----------
    ok : bool
    n_records : int
    n_slab : int
        Records proved slab by slab (the whole-box contraction did not land inside ``B'``).
    failed : tuple of int
        Box ids whose removed part did not re-prove (at most 20 listed).
    message : str
    """

    ok: bool
    n_records: int
    n_slab: int
    failed: tuple
    message: str = ""


# ---- constraints -------------------------------------------------------------------------------
def _conjuncts(constraint) -> list:
    """``(expr, lo, hi)`` with ``lo <= expr <= hi`` (None: unbounded side) per relational conjunct
    (strict ones by their closure; disjunctions are left out, which only weakens the check)."""
    c = to_nnf(sp.sympify(constraint), simplify=False)
    out = []
    for r in (c.args if isinstance(c, sp.And) else (c,)):
        if isinstance(r, sp.GreaterThan | sp.StrictGreaterThan):
            out.append(_shifted(r.lhs - r.rhs, True, False))
        elif isinstance(r, sp.LessThan | sp.StrictLessThan):
            out.append(_shifted(r.lhs - r.rhs, False, True))
        elif isinstance(r, sp.Equality):
            out.append(_shifted(r.lhs - r.rhs, True, True))
    return out


def _shifted(e, lower: bool, upper: bool):
    """``(rest, lo, hi)`` for ``0 <= e`` / ``e <= 0`` with ``e = c + rest``, ``c`` a number:
    the bounds ``-c`` rounded outward (a weaker constraint). Without the constant, ``rest`` is
    the same SymPy node as in the objective (e.g. ``||q_i - q_j||^2`` under a square root), so a
    narrowing of it serves both, as in the engine's DAG."""
    c, rest = e.as_coeff_Add()
    if c == 0 or not rest.free_symbols:
        return e, arb(0) if lower else None, arb(0) if upper else None
    v = _exact(-c)
    return rest, v.lo if lower else None, v.hi if upper else None


def _exact_values(e) -> tuple[Fraction, ...]:
    """The exact rationals a SymPy number stands for: an integer or rational exactly, a Float as
    both its binary value and the decimal it prints as (as the checker's printer encloses it)."""
    if isinstance(e, sp.Float):
        return tuple(sorted({Fraction(int(sp.Rational(e).p), int(sp.Rational(e).q)),
                             Fraction(str(e))}))
    if isinstance(e, sp.Rational):
        return (Fraction(int(e.p), int(e.q)),)
    raise CanavError(f"constant: unsupported number {e!r}")


def _exact(e) -> ArbInterval:
    vals = [as_ai(q.numerator) / as_ai(q.denominator) for q in _exact_values(e)]
    out = vals[0]
    for v in vals[1:]:
        out = out.union(v)
    return out


# ---- the scalar arb HC4 ------------------------------------------------------------------------
class _Arb:
    """Forward enclosure and backward narrowing of SymPy expressions over one box, in arb."""

    def __init__(self, symbols):
        self.symbols = tuple(symbols)
        self.opaque: dict = {}

    def forward(self, e, env, memo, nar=None):
        if nar is not None and e in nar:
            return nar[e]
        if e in memo:
            return memo[e]
        if isinstance(e, sp.Symbol):
            v = env[e]
        elif isinstance(e, sp.Number):
            v = _exact(e)
        elif isinstance(e, sp.Add):
            v = self.forward(e.args[0], env, memo, nar)
            for a in e.args[1:]:
                v = v + self.forward(a, env, memo, nar)
        elif isinstance(e, sp.Mul):
            v = self.forward(e.args[0], env, memo, nar)
            for a in e.args[1:]:
                v = v * self.forward(a, env, memo, nar)
        elif isinstance(e, sp.Pow) and e.exp.is_Integer and int(e.exp) != 0:
            b, n = self.forward(e.base, env, memo, nar), int(e.exp)
            p = b if abs(n) == 1 else ai._sqr(b) if abs(n) == 2 else ai._pow(b, abs(n))
            v = p if n > 0 else as_ai(1) / p
        elif isinstance(e, sp.Pow) and e.exp == sp.S.Half:
            v = ai._sqrt(self.forward(e.base, env, memo, nar))
        elif isinstance(e, sp.Abs):
            v = abs(self.forward(e.args[0], env, memo, nar))
        elif isinstance(e, sp.Max | sp.Min):
            fn = ai._max if isinstance(e, sp.Max) else ai._min
            vs = [self.forward(a, env, memo, nar) for a in e.args]
            v = vs[0]
            for w in vs[1:]:
                v = fn(v, w)
        elif isinstance(e, UnitX | UnitY):
            a, b = (self.forward(t, env, memo, nar) for t in e.args)
            v = ai._unit_x(a, b) if isinstance(e, UnitX) else ai._unit_y(a, b)
        else:  # anything else: the arb printer's enclosure, forward only
            v = self._opaque(e, env)
        memo[e] = v
        return v

    def _opaque(self, e, env):
        fn = self.opaque.get(e)
        if fn is None:
            fn = self.opaque[e] = arb_code(list(self.symbols), [e], name="opaque").interval
        return as_ai(fn(*(env[s] for s in self.symbols))[0])

    def backward(self, e, z, env, memo, nar) -> bool:
        """Narrow the subexpressions of ``e`` (value in ``z``); False when a node empties."""
        old = nar.get(e, memo[e])
        new = old.intersection(z)
        if new is None:
            return False
        nar[e] = new
        if isinstance(e, sp.Symbol):
            env[e] = new
            return True
        args = e.args
        if isinstance(e, sp.Add | sp.Mul):
            vals = [nar.get(a, memo[a]) for a in args]
            for i, a in enumerate(args):
                rest = None
                for j, w in enumerate(vals):
                    if j != i:
                        rest = w if rest is None else (rest + w if isinstance(e, sp.Add)
                                                       else rest * w)
                if isinstance(e, sp.Add):
                    cand = new - rest
                elif rest.whole or (rest.lo <= 0 <= rest.hi):
                    continue
                else:
                    cand = new / rest
                if not self.backward(a, cand, env, memo, nar):
                    return False
                vals[i] = nar.get(a, memo[a])
            return True
        if isinstance(e, sp.Pow) and e.exp.is_Integer and int(e.exp) != 0:
            n = int(e.exp)
            if n < 0:
                if new.whole or new.lo <= 0 <= new.hi:
                    return True
                new = as_ai(1) / new
                n = -n
            if n == 1:
                return self.backward(e.base, new, env, memo, nar)
            return self._root(e.base, new, n, env, memo, nar)
        if isinstance(e, sp.Pow) and e.exp == sp.S.Half:
            if new.whole:
                return True
            lo = new.lo if new.lo >= 0 else arb(0)
            if new.hi < 0:
                return False
            return self.backward(e.base, ai._sqr(ArbInterval(lo, new.hi)), env, memo, nar)
        if isinstance(e, sp.Abs):
            return self._branches(args[0], new, env, memo, nar)
        if isinstance(e, sp.Max | sp.Min) and len(args) == 2:
            a, b = args
            s = 1 if isinstance(e, sp.Max) else -1
            va, vb = nar.get(a, memo[a]), nar.get(b, memo[b])
            if new.whole:
                return True
            # max: both <= z.hi; one certainly below z.lo makes the other the max (min: mirror)
            for x, vy in ((a, vb), (b, va)):
                cap = ArbInterval(arb("-inf"), new.hi) if s == 1 else \
                    ArbInterval(new.lo, arb("inf"))
                if not self._cap(x, cap, s, env, memo, nar):
                    return False
                if not vy.whole and ((s == 1 and vy.hi < new.lo) or (s == -1 and vy.lo > new.hi)):
                    if not self.backward(x, new, env, memo, nar):
                        return False
            return True
        return True  # unit vectors, opaque nodes: forward only

    def _cap(self, x, cap, s, env, memo, nar) -> bool:
        v = nar.get(x, memo[x])
        if v.whole:
            return True
        if s == 1:
            if v.lo > cap.hi:
                return False
            return self.backward(x, ArbInterval(v.lo, cap.hi if cap.hi < v.hi else v.hi),
                                 env, memo, nar)
        if v.hi < cap.lo:
            return False
        return self.backward(x, ArbInterval(cap.lo if cap.lo > v.lo else v.lo, v.hi),
                             env, memo, nar)

    def _branches(self, x, r, env, memo, nar) -> bool:
        """``x`` narrowed to ``{t : |t| in r}`` (hull of the branches ``x`` meets)."""
        if r.whole:
            return True
        if r.hi < 0:
            return False
        lo = r.lo if r.lo >= 0 else arb(0)
        v = nar.get(x, memo[x])
        pos = ArbInterval(lo, r.hi).intersection(v)
        neg = ArbInterval(-r.hi, -lo).intersection(v)
        if pos is None and neg is None:
            return False
        hull = pos if neg is None else neg if pos is None else neg.union(pos)
        return self.backward(x, hull, env, memo, nar)

    def _root(self, x, z, n, env, memo, nar) -> bool:
        if z.whole:
            return True
        if n % 2 == 0:
            if z.hi < 0:
                return False
            lo = _root_lo(z.lo, n) if z.lo > 0 else arb(0)
            return self._branches(x, ArbInterval(lo, _root_hi(z.hi, n)), env, memo, nar)
        lo = _root_lo(z.lo, n) if z.lo >= 0 else -_root_hi(-z.lo, n)
        hi = _root_hi(z.hi, n) if z.hi >= 0 else -_root_lo(-z.hi, n)
        return self.backward(x, ArbInterval(lo, hi), env, memo, nar)

    def contract(self, box, constraints, rounds=_ROUNDS):
        """Contract ``box`` (list of ArbInterval) under ``constraints``; None when emptied."""
        env = dict(zip(self.symbols, box, strict=True))
        for _ in range(rounds):
            before = [env[s] for s in self.symbols]
            # node enclosures and narrowings are shared by the constraints of a round: each is
            # valid for every point of the box that satisfies all the constraints
            memo: dict = {}
            nar: dict = {}
            for expr, a, b in constraints:
                z = self.forward(expr, env, memo, nar)
                if z.whole:
                    if a is None or b is None:
                        continue
                    target = ArbInterval(a, b)
                else:
                    lo = z.lo if a is None or z.lo >= a else a
                    hi = z.hi if b is None or z.hi <= b else b
                    if lo > hi:
                        return None
                    target = ArbInterval(lo, hi)
                if not self.backward(expr, target, env, memo, nar):
                    return None
            after = [env[s] for s in self.symbols]
            if all(_same(u, v) for u, v in zip(before, after, strict=True)):
                break
        return [env[s] for s in self.symbols]


def _same(u, v) -> bool:
    if u.whole or v.whole:
        return u.whole and v.whole
    return bool(u.lo == v.lo) and bool(u.hi == v.hi)


def _root_lo(v, n):
    if v == 0:
        return arb(0)
    r = v.root(n)
    return r.lower() if r.is_finite() else arb(0)


def _root_hi(v, n):
    if v == 0:
        return arb(0)
    r = v.root(n)
    return r.upper() if r.is_finite() else arb("inf")


# ---- the check -----------------------------------------------------------------------------
def _inside(box, lo, hi) -> bool:
    """``box`` (ArbIntervals) within the float box ``[lo, hi]``."""
    for v, a, b in zip(box, lo, hi, strict=True):
        if v.whole or not (v.lo >= arb(float(a)) and v.hi <= arb(float(b))):
            return False
    return True


def _empty_on(hc4, constraints, lo, hi, scale, depth) -> bool:
    box = [ArbInterval.from_floats(a, b) for a, b in zip(lo, hi, strict=True)]
    if hc4.contract(box, constraints) is None:
        return True
    if depth <= 0:
        return False
    j = int(np.argmax((hi - lo) / scale))
    m = lo[j] + (hi[j] - lo[j]) / 2.0
    if not lo[j] < m < hi[j]:
        return False
    hi1, lo2 = hi.copy(), lo.copy()
    hi1[j], lo2[j] = m, m
    return (_empty_on(hc4, constraints, lo, hi1, scale, depth - 1)
            and _empty_on(hc4, constraints, lo2, hi, scale, depth - 1))


def _slabs(lo, hi, clo, chi):
    """The boxes of ``[lo, hi] - [clo, chi]`` (at most two per dimension, disjoint interiors)."""
    cur_lo, cur_hi = lo.copy(), hi.copy()
    for j in range(lo.size):
        if clo[j] > cur_lo[j]:
            a_hi = cur_hi.copy()
            a_hi[j] = clo[j]
            yield cur_lo.copy(), a_hi
            cur_lo[j] = clo[j]
        if chi[j] < cur_hi[j]:
            b_lo = cur_lo.copy()
            b_lo[j] = chi[j]
            yield b_lo, cur_hi.copy()
            cur_hi[j] = chi[j]


def check_contractions(tree, f_expr, constraint, symbols, claim: float, *,
                       prec: int = 64) -> ContractionCheck:
    """Re-prove every contraction of ``tree`` (see the module docstring).

    Parameters
    ----------
    tree : ProofTree
    f_expr : sympy.Expr, sequence of sympy.Expr, or None
        The objective (its equivalent forms), None for an emptiness tree.
    constraint : sympy Boolean
        The region's constraint.
    symbols : sequence of sympy.Symbol
        The box dimensions, in the tree's order.
    claim : float
        The sound side being checked (``U`` of a sup tree, ``L`` of an inf tree).
    prec : int, keyword-only
        arb precision in bits.

    Returns
    -------
    ContractionCheck
    """
    ids, pre_lo, pre_hi, post_lo, post_hi = tree.contractions()
    if ids.size == 0:
        return ContractionCheck(True, 0, 0, ())
    constraints = _conjuncts(constraint)
    if tree.kind != "empty":
        forms = list(f_expr) if isinstance(f_expr, list | tuple) else [f_expr]
        c = arb(float(claim))
        if math.isfinite(claim):
            constraints += [(sp.sympify(f), c, None) if tree.kind == "sup"
                            else (sp.sympify(f), None, c) for f in forms]
        elif (tree.kind == "sup" and claim == math.inf) or (tree.kind == "inf"
                                                          and claim == -math.inf):
            return ContractionCheck(True, int(ids.size), 0, ())  # a trivial claim
    hc4 = _Arb(symbols)
    scale = np.where(tree.root_hi > tree.root_lo, tree.root_hi - tree.root_lo, 1.0)
    failed, n_slab = [], 0
    old = ctx.prec
    ctx.prec = prec
    try:
        for k in range(ids.size):
            lo, hi = pre_lo[k], pre_hi[k]
            emptied = bool(np.isnan(post_lo[k]).all())
            box = [ArbInterval.from_floats(a, b) for a, b in zip(lo, hi, strict=True)]
            got = hc4.contract(box, constraints)
            if got is None or (not emptied and _inside(got, post_lo[k], post_hi[k])):
                continue
            n_slab += 1
            pieces = [(lo, hi)] if emptied else list(_slabs(lo, hi, post_lo[k], post_hi[k]))
            if not all(_empty_on(hc4, constraints, a, b, scale, _SLAB_DEPTH) for a, b in pieces):
                failed.append(int(ids[k]))
    finally:
        ctx.prec = old
    msg = "" if not failed else (f"{len(failed)} of {ids.size} contractions did not re-prove "
                                 f"(boxes {failed[:20]})")
    return ContractionCheck(not failed, int(ids.size), n_slab, tuple(failed[:20]), msg)

