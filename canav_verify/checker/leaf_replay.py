"""The checker's own replay of a recorded bisection tree, leaf by leaf, in arb.

For every leaf of the tree (:mod:`.tree_reader`) over a region of :mod:`.rebuilt_regions`:

* ``OUTSIDE``: the region's constraint must be certainly false on the leaf box;
* ``BOUNDED``: ``f <= claim`` (sup) or ``f >= claim`` (inf) on the box, or the box certainly
  outside the region, or a one-sided relaxed form ``outer(inner + s sum lambda_k g_k)`` built
  from the tree's multipliers proves it on the box's part of the region (``g_k <= 0`` are the
  constraint's top-level conjuncts, ``s = +1`` for inf, ``-1`` for sup); each with the natural
  enclosure and then with the mean-value form ``u(c) + sum du/dz_k(X) (X_k - c_k)``; a sup of
  a norm of affine vectors times factors also by its vertex bound (:mod:`.vertex`, fast path and
  arb),
  and a sup of a product of clamps and square roots by its second-order Taylor bound or its
  monotonicity test (:mod:`.taylor`, fast path and arb).

Fast path first (``arith="auto"``): the natural enclosures of the objective forms and of the
constraint, then the mean-value forms, are evaluated for all leaves at once in the checker's
vectorised directed-rounding intervals (:mod:`.directed`, the same generated code); only the
leaves this cannot decide go on.
Each test then runs in arb balls and in intervals with exact arb end points (:mod:`.arb_code`),
leaf by leaf. A leaf that does not re-prove at once is bisected by the replay up to
``refine_depth`` levels (the pieces cover the leaf, so this cannot make a false claim pass); the
replay stops at the first leaf that still does not re-prove (fail fast), naming it.
``arith="arb"`` (or ``CANAV_CHECKER_ARITH=arb``) skips the fast path.

Contraction records (issue 21): the leaves are the contracted boxes; the part each contraction
removed is cut into slabs (:mod:`.contraction_replay`) and every slab is re-proved like a leaf
(``OUTSIDE`` for an emptiness tree, else ``BOUNDED``: outside the region or within the claim),
fast path first, then the checker's vectorised HC4 in directed rounding on the records
(:mod:`.directed_hc4`), then arb with the same refinement, then the checker's arb HC4
(:mod:`.contract`) on the record.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import sympy as sp
from flint import arb, ctx

from canav_verify.checker import contraction_replay, fpu_mode
from canav_verify.checker.arb_code import arb_code
from canav_verify.checker.arb_endpoints import ArbInterval
from canav_verify.checker.directed import Unsupported, const, from_floats
from canav_verify.checker.taylor import TaylorTest
from canav_verify.checker.tree_reader import OUTSIDE
from canav_verify.checker.vertex import VertexTest
from canav_verify.symbolic.functions import UnitX, UnitY

__all__ = ["Replay", "replay_tree"]

_SMOOTH = (sp.Max, sp.Min, sp.Abs, sp.exp, sp.log, UnitX, UnitY)
"""Heads the mean-value form is sound for (no jump a bounded derivative hides)."""


@dataclass(frozen=True)
class Replay:
    """Outcome of :func:`replay_tree`: ok, leaves, refined leaves, the first failure, the leaves
    (and contraction slabs) the fast path decided, the contraction records re-proved, and of
    those the ones the directed HC4 (:mod:`.directed_hc4`) and the arb HC4 (:mod:`.contract`)
    re-proved, with the seconds each took."""

    ok: bool
    n_leaves: int
    n_refined: int
    seconds: float
    message: str = ""
    n_fast: int = 0
    n_contractions: int = 0
    n_hc4_directed: int = 0
    n_hc4_arb: int = 0
    seconds_hc4_directed: float = 0.0
    seconds_hc4_arb: float = 0.0


def _ball(lo: float, hi: float):
    return arb(lo).union(arb(hi))


_SIDES = {"ball": _ball, "interval": ArbInterval.from_floats}


def _split(form):
    """``(outer, inner)``: ``("sqrt", u)`` for ``sqrt(u)``, else ``(None, form)``."""
    form = sp.sympify(form)
    if isinstance(form, sp.Pow) and form.exp == sp.Rational(1, 2):
        return "sqrt", form.base
    return None, form


def _conjuncts(constraint) -> tuple:
    """The top-level ``a <= b`` (``<``, ``>=``, ``>``) of the constraint as ``g <= 0``, in
    SymPy's canonical order (the numbering of the recorded multipliers)."""
    parts = constraint.args if isinstance(constraint, sp.And) else (constraint,)
    out = []
    for r in parts:
        if isinstance(r, sp.LessThan | sp.StrictLessThan):
            out.append(r.lhs - r.rhs)
        elif isinstance(r, sp.GreaterThan | sp.StrictGreaterThan):
            out.append(r.rhs - r.lhs)
    return tuple(sorted(out, key=sp.default_sort_key))


def _relaxed(forms, constraint, kind, multipliers) -> list:
    if not multipliers:
        return []
    g = _conjuncts(constraint)
    if any(k >= len(g) for k, _ in multipliers):
        return []  # a multiplier of no conjunct: nothing to relax with (never unsound)
    s = 1 if kind == "inf" else -1
    term = sp.Add(*(sp.Rational(float(lam)) * g[k] for k, lam in multipliers))
    out = []
    for f in forms:
        outer, inner = _split(f)
        out.append(sp.sqrt(inner + s * term) if outer == "sqrt" else inner + s * term)
    return out


class _Leaves:
    def __init__(self, kind, forms, region, claim, multipliers, refine_depth):
        self.kind, self.claim, self.depth = kind, claim, refine_depth
        self.syms = list(region.symbols)
        self.scale = [(b - a) if b > a else 1.0 for a, b in zip(region.lo, region.hi,
                                                                  strict=True)]
        c = region.constraint
        self.T = None if c is sp.true else arb_code(self.syms, [c], name="constraint")
        self.trivial = kind == "empty" or claim == (math.inf if kind == "sup" else -math.inf)
        self.F = self.R = None
        self.mv = None  # mean-value code, compiled on first need
        self.vertex = None  # vertex tests (.vertex), built on first need
        self.taylor, self.region = None, region  # Taylor / monotone test (.taylor), likewise
        self.constraint = c  # issues 16, 21: the vertex test cuts off the wall's discs
        if not self.trivial:
            self.F = arb_code(self.syms, forms, name="objective")
            self.relaxed = _relaxed(forms, c, kind, multipliers)
            self.R = arb_code(self.syms, self.relaxed, name="relaxed") if self.relaxed else None
            self.forms = list(forms)

    def _mean_value_parts(self, f):
        outer, inner = _split(f)
        if not all(isinstance(h, _SMOOTH) for h in inner.atoms(sp.Function)):
            return []
        grads = [(k, sp.diff(inner, z)) for k, z in enumerate(self.syms)]
        live = [(k, g) for k, g in grads if g != 0]
        try:
            box = arb_code(self.syms, [inner] + [g for _, g in live], name="mean_value")
            point = arb_code(self.syms, [inner], name="at_centre")
        except NotImplementedError:
            return []  # a derivative arb cannot enclose: the natural enclosure only
        return [(outer, [k for k, _ in live], box, point)]

    def _proves(self, arith, vals) -> bool:
        c = self.claim
        if arith == "ball":  # a NaN ball compares False both ways
            return any(bool(v <= c) if self.kind == "sup" else bool(v >= c) for v in vals)
        return any(not v.whole and (bool(v.hi <= c) if self.kind == "sup" else bool(v.lo >= c))
                   for v in vals)

    def _outside(self, arith, args) -> bool:
        return self.T is not None and bool(getattr(self.T, arith)(*args)[0].no)

    def _mean_value(self, arith, lo, hi) -> bool:
        if self.mv is None:
            self.mv = [p for f in self.forms + self.relaxed for p in self._mean_value_parts(f)]
        side = _SIDES[arith]
        mid = [min(max(a + (b - a) / 2.0, a), b) for a, b in zip(lo, hi, strict=True)]
        X = [side(a, b) for a, b in zip(lo, hi, strict=True)]
        C = [side(v, v) for v in mid]
        for outer, live, box, point in self.mv:
            vals = getattr(box, arith)(*X)
            u = getattr(point, arith)(*C)[0]
            for n, k in enumerate(live):
                u = u + vals[1 + n] * (X[k] - C[k])
            if outer == "sqrt":
                if self.kind == "inf" and self.claim <= 0:
                    return True  # a square root is >= 0
                if self.kind == "sup" and self.claim < 0:
                    continue
                t = arb(self.claim) * arb(self.claim)
                if arith == "ball":
                    ok = bool(u >= t) if self.kind == "inf" else bool(u <= t)
                else:
                    ok = not u.whole and (bool(u.lo >= t) if self.kind == "inf"
                                          else bool(u.hi <= t))
            else:
                ok = self._proves(arith, [u])
            if ok:
                return True
        return False

    def once(self, lo, hi, code) -> bool:
        for arith, side in _SIDES.items():
            args = [side(a, b) for a, b in zip(lo, hi, strict=True)]
            if code != OUTSIDE and (self.trivial or self._proves(arith, self.F_of(arith, args))):
                return True
            if self._outside(arith, args):
                return True
        return code != OUTSIDE and (any(self._mean_value(a, lo, hi) for a in _SIDES)
                                    or self._vertex_arb(lo, hi) or self._taylor_arb(lo, hi))

    def _taylor_arb(self, lo, hi) -> bool:
        """The Taylor and monotonicity tests in arb (:mod:`.taylor`; a sup only)."""
        if self.trivial or self.kind != "sup":
            return False
        if self.taylor is None:
            self.taylor = TaylorTest(self.forms[0], self.syms, self.region, self.claim)
        return self.taylor.proves_arb(lo, hi)

    def _vertex_tests(self) -> list:
        if self.vertex is None:
            self.vertex = [VertexTest(f, self.syms, self.claim, self.constraint)
                           for f in self.forms]
        return self.vertex

    def _vertex_arb(self, lo, hi) -> bool:
        """The vertex test in arb (issues 16, 21: the arb-only path had none)."""
        return not self.trivial and self.kind == "sup" and any(
            v.proves_arb(lo, hi) for v in self._vertex_tests())

    def fast(self, lo, hi, codes, chunk: int = 32768) -> np.ndarray:
        """Which boxes the directed-rounding natural enclosures decide (a boolean array)."""
        out = np.zeros(len(codes), dtype=bool)
        if not fpu_mode.available() or not len(codes):
            return out
        try:
            for a in range(0, len(codes), chunk):
                b = min(a + chunk, len(codes))
                out[a:b] = self._fast_chunk(lo[a:b], hi[a:b], codes[a:b])
        except Unsupported:
            out[:] = False  # an operation outside the fast arithmetic: arb decides
        return out

    def _fast_chunk(self, lo, hi, codes) -> np.ndarray:
        X = [from_floats(lo[:, k], hi[:, k]) for k in range(lo.shape[1])]
        ok = np.zeros(len(codes), dtype=bool)
        bounded = codes != OUTSIDE
        if self.trivial:
            ok |= bounded
        elif bounded.any():
            vals = list(self.F.directed(*X)) + (list(self.R.directed(*X)) if self.R else [])
            for v in vals:
                ok |= bounded & ((v.hi <= self.claim) if self.kind == "sup"
                                 else (v.lo >= self.claim))
        if self.T is not None and not ok.all():
            try:
                ok |= np.broadcast_to(self.T.directed(*X)[0].no, ok.shape)
            except Unsupported:
                pass  # the region's test needs arb (eq 51's log, erfc); the others still run
        todo = bounded & ~ok
        if not self.trivial and todo.any():
            try:
                ok[todo] = self._mean_value_fast(lo[todo], hi[todo])
            except Unsupported:
                pass  # an operation outside the fast arithmetic: arb decides these
        todo = bounded & ~ok
        if not self.trivial and self.kind == "sup" and todo.any():
            try:
                for v in self._vertex_tests():
                    ok[todo] |= v.proves(lo[todo], hi[todo])
            except Unsupported:
                pass
        todo = bounded & ~ok
        if not self.trivial and self.kind == "sup" and todo.any():  # issues 16, 21 (.taylor)
            if self.taylor is None:
                self.taylor = TaylorTest(self.forms[0], self.syms, self.region, self.claim)
            try:
                ok[todo] |= self.taylor.proves(lo[todo], hi[todo])
            except Unsupported:
                pass
        return ok & ~np.isnan(lo).any(axis=1) & ~np.isnan(hi).any(axis=1)

    def _mean_value_fast(self, lo, hi) -> np.ndarray:
        """The mean-value test of :meth:`_mean_value` for a batch of boxes, in directed
        rounding: ``u(c) + sum du/dz_k(X) (X_k - c_k)`` against the claim (its square under a
        square root, rounded to the weaker side)."""
        if self.mv is None:
            self.mv = [p for f in self.forms + self.relaxed for p in self._mean_value_parts(f)]
        ok = np.zeros(len(lo), dtype=bool)
        if not self.mv:
            return ok
        with np.errstate(all="ignore"):  # a NaN row (an emptied leaf) decides nothing
            mid = np.minimum(np.maximum(lo + (hi - lo) / 2.0, lo), hi)
        X = [from_floats(lo[:, k], hi[:, k]) for k in range(lo.shape[1])]
        C = [from_floats(mid[:, k], mid[:, k]) for k in range(lo.shape[1])]
        c = self.claim
        for outer, live, box, point in self.mv:
            vals = box.directed(*X)
            u = point.directed(*C)[0]
            for n, k in enumerate(live):
                u = u + vals[1 + n] * (X[k] - C[k])
            if outer == "sqrt":
                if self.kind == "inf" and c <= 0:
                    return np.ones(len(lo), dtype=bool)  # a square root is >= 0
                if self.kind == "sup" and c < 0:
                    continue
                t = (const(c) * const(c))  # c^2 enclosed; compare with the weaker end
                ok |= (u.lo >= t.hi) if self.kind == "inf" else (u.hi <= t.lo)
            else:
                ok |= (u.hi <= c) if self.kind == "sup" else (u.lo >= c)
        return ok

    def F_of(self, arith, args):
        vals = list(getattr(self.F, arith)(*args))
        if self.R is not None:
            vals += list(getattr(self.R, arith)(*args))
        return vals

    def prove(self, lo, hi, code, depth) -> bool:
        if self.once(lo, hi, code):
            return True
        if depth >= self.depth:
            return False
        j = max(range(len(lo)), key=lambda k: (hi[k] - lo[k]) / self.scale[k])
        m = lo[j] + (hi[j] - lo[j]) / 2.0
        if not lo[j] < m < hi[j]:
            return False
        hi1, lo2 = list(hi), list(lo)
        hi1[j] = lo2[j] = m
        return self.prove(lo, hi1, code, depth + 1) and self.prove(lo2, hi, code, depth + 1)


def replay_tree(tree, forms, region, claim: float, *, prec: int = 64,
                refine_depth: int = 4, arith: str = "auto") -> Replay:
    """Re-prove every leaf (and every contraction record) of a recorded tree over ``region``.

    Parameters
    ----------
    tree : RecordedTree
    forms : list of sympy.Expr
        The objective (its equivalent forms); ignored for an emptiness tree.
    region : CheckRegion
    claim : float
        The certificate's sound side (``sup f <= claim``, ``inf f >= claim``).
    prec : int
        arb working precision in bits.
    refine_depth : int
        Levels of extra bisection below a recorded leaf before it fails.
    arith : {"auto", "arb"}
        ``"auto"``: the fast directed-rounding pass first (when its self-test passed), arb for
        the rest; ``"arb"``: arb only.
    """
    t0 = time.perf_counter()
    if arith not in ("auto", "arb"):
        raise ValueError(f"arith: must be 'auto' or 'arb', got {arith!r}")
    n_leaves = tree.n_leaves
    counts = {"fast": 0, "refined": 0, "contractions": 0, "hc4_directed": 0, "hc4_arb": 0,
              "hc4_directed_s": 0.0, "hc4_arb_s": 0.0}

    def done(ok, msg=""):
        return Replay(ok, n_leaves, counts["refined"], time.perf_counter() - t0, msg,
                      counts["fast"], counts["contractions"], counts["hc4_directed"],
                      counts["hc4_arb"], counts["hc4_directed_s"], counts["hc4_arb_s"])

    if tree.symbols != region.names:
        return done(False, f"tree dimensions {tree.symbols} are not the region's {region.names}")
    if any(a > b for a, b in zip(tree.root_lo, region.lo, strict=True)) or any(
            a < b for a, b in zip(tree.root_hi, region.hi, strict=True)):
        return done(False, "the tree's root box does not contain the region's root box")
    if tree.kind == "empty" and np.any(tree.leaf_codes != OUTSIDE):
        return done(False, "an emptiness tree with a leaf not claimed outside")
    if tree.kind != "empty" and math.isnan(claim):
        return done(False, "no claim to prove")
    leaves = _Leaves(tree.kind, forms, region, claim, tree.multipliers, refine_depth)
    old = ctx.prec
    ctx.prec = prec
    try:
        msg = _replay_leaves(leaves, tree, arith, refine_depth, counts)
        if not msg and tree.contractions and tree.contractions[0].size:
            msg = contraction_replay.replay(leaves, tree, forms, region, claim, arith,
                                            refine_depth, prec, counts)
    finally:
        ctx.prec = old
    return done(not msg, msg)


def _replay_leaves(leaves, tree, arith, refine_depth, counts) -> str:
    """The first leaf that does not re-prove, named (empty: all re-proved)."""
    lo, hi, codes = tree.leaf_lo, tree.leaf_hi, tree.leaf_codes
    gone = np.isnan(lo).all(axis=1) & np.isnan(hi).all(axis=1)  # emptied: see the records
    fast = leaves.fast(lo, hi, codes) if arith == "auto" else np.zeros(len(codes), bool)
    counts["fast"] += int(fast.sum())
    for n in np.flatnonzero(~(fast | gone)):
        a, b, code = tuple(lo[n].tolist()), tuple(hi[n].tolist()), int(codes[n])
        if leaves.prove(a, b, code, refine_depth):  # no refinement first
            continue
        if refine_depth and leaves.prove(a, b, code, 0):
            counts["refined"] += 1
            continue
        what = "outside the region" if code == OUTSIDE else "bounded by the claim"
        return (f"leaf {n} (box {int(tree.leaf_ids[n])}) does not re-prove {what} within "
                f"{refine_depth} bisection levels")
    return ""

