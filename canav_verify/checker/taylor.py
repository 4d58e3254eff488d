"""The checker's own second-order tests of a sup leaf: Taylor bound and monotonicity.

For a quantity ``f = prod_k a_k`` whose factors are square roots, positive numbers and clamps
``Max(e, beta)`` with ``beta >= e`` a top-level conjunct of the region (eq 49's ``beta'
||grad_x J|| ||x||``), the checker builds from its own expression ``g~ = sum_k log b_k`` (each
clamp replaced by ``beta``, checked here by expanding ``beta - e`` against the conjunct), so
``g~ = log f`` on the region, and its gradient ``G`` and Hessian ``H`` (SymPy). ``g~`` is
analytic on a box where every ``log`` argument, every base of a fractional or negative power and
every ``UnitX``/``UnitY`` argument's squared norm is enclosed above 0 (the domain test).
``B+`` is the leaf ``B`` widened by ``w / 256`` on each side and clipped to the region's root
box; the domain, ``H`` and ``G`` are enclosed on ``B+``, in directed rounding
(:mod:`.directed`), ``log`` by :mod:`.directed_log`. A leaf is re-proved when either

* **Taylor:** ``g~(c) + sum_j max_{|t| <= r_j} (A_j t + h_j t^2 / 2) + sum_{j<k} |H_jk| r_j r_k
  <= L`` with ``c`` the leaf's split point, ``r_j`` the half-widths, ``A_j = |G_j(c)|``, ``h_j``
  the upper end of ``H_jj(B+)`` and ``L`` arb's lower bound of ``log(claim)`` (Taylor's theorem
  with the Lagrange remainder on the segment from ``c``, inside ``B``); or
* **monotone:** for some coordinate ``k`` and sign ``s``, ``s G_k > 0`` on ``B+`` (natural
  enclosure intersected with ``G_k(c) + sum_j H_kj(B+) (B+_j - c_j)``), every top-level conjunct
  whose symbols include ``z_k`` certainly true on ``B+``, the exit face strictly inside the root
  box with ``B+`` reaching past it, and ``B+`` reaching past ``B`` on every side not on the root
  box. Then no point where ``sup f`` over the region is approached lies in ``B`` (the argument is
  in :mod:`canav_verify.bounds.monotone`), so the leaf needs no bound; every other leaf is
  proved by the replay.

:meth:`TaylorTest.proves` runs both in the fast directed-rounding arithmetic on a batch of
leaves; :meth:`TaylorTest.proves_arb` runs the same tests in arb on one leaf (the box values in
intervals with exact arb ends, the rest in balls): the replay's arb stage, and the whole replay
where the fast arithmetic is off. Nothing of the engine is imported.
"""

from __future__ import annotations

import math

import numpy as np
import sympy as sp
from flint import arb, ctx

from canav_verify.checker import directed_log
from canav_verify.checker.arb_code import arb_code
from canav_verify.checker.arb_endpoints import ArbInterval
from canav_verify.checker.directed import Batch, Unsupported, from_floats
from canav_verify.symbolic.functions import UnitX, UnitY

__all__ = ["TaylorTest", "log_form"]

_WIDEN = 256


def _implied(constraint) -> list:
    parts = constraint.args if isinstance(constraint, sp.And) else (constraint,)
    out = []
    for r in parts:
        if isinstance(r, sp.GreaterThan | sp.StrictGreaterThan):
            out.append(sp.expand(r.lhs - r.rhs))
        elif isinstance(r, sp.LessThan | sp.StrictLessThan):
            out.append(sp.expand(r.rhs - r.lhs))
    return out


def log_form(form, constraint):
    """``(factors, domain)`` of ``g~ = sum log factors`` for the product ``form``, or None.

    A clamp ``Max(e, beta)`` (one positive number ``e``) becomes ``beta`` only when ``beta - e``
    expands to the ``lhs - rhs`` of a top-level ``>=`` conjunct of the region; a square root and
    a positive number stay. Any other factor, or a function head other than ``log``,
    ``UnitX``, ``UnitY`` in the result: None.
    """
    implied = _implied(sp.sympify(constraint))
    factors = []
    for a in sp.Mul.make_args(sp.sympify(form)):
        if a.is_Number and a > 0:
            factors.append(a)
        elif isinstance(a, sp.Pow) and a.exp == sp.Rational(1, 2):
            factors.append(a)
        elif isinstance(a, sp.Max) and len(a.args) == 2:
            e, beta = sorted(a.args, key=lambda t: not t.is_Number)
            if not (e.is_Number and e > 0 and not beta.is_Number):
                return None
            if not any(sp.expand(beta - e - s) == 0 for s in implied):
                return None
            factors.append(beta)
        else:
            return None
    g = sp.Add(*(sp.log(a, evaluate=False) for a in factors), evaluate=False)
    if any(not isinstance(h, sp.log | UnitX | UnitY) for h in g.atoms(sp.Function)):
        return None
    domain = []
    for e in sp.preorder_traversal(g):
        if isinstance(e, sp.log):
            domain.append(e.args[0])
        elif isinstance(e, sp.Pow) and not (e.exp.is_Integer and e.exp >= 0):
            domain.append(e.base)
        elif isinstance(e, UnitX | UnitY):
            domain.append(e.args[0] ** 2 + e.args[1] ** 2)
    return factors, list(dict.fromkeys(domain))


def _log_lower(claim: float) -> float:
    """A double at or below ``log(claim)`` (arb, then one ulp down)."""
    old = ctx.prec
    ctx.prec = 128
    try:
        v = float(arb(claim).log().lower())
    finally:
        ctx.prec = old
    return math.nextafter(v, -math.inf)


class TaylorTest:
    """``proves(lo, hi) -> bool array``: leaves re-proved by the Taylor or monotonicity test.

    Parameters
    ----------
    form : sympy.Expr
        The checker's expression of the quantity (a sup).
    syms : sequence of Symbol
    region : CheckRegion
        Its constraint (conjuncts, clamps) and root box.
    claim : float
        The sound side (``f <= claim``).
    """

    def __init__(self, form, syms, region, claim: float):
        self.syms = list(syms)
        d = self.d = len(self.syms)
        self.root_lo = np.asarray(region.lo, dtype=np.float64)
        self.root_hi = np.asarray(region.hi, dtype=np.float64)
        parts = log_form(form, region.constraint) if claim > 0 else None
        self.ok = parts is not None and math.isfinite(claim)
        if not self.ok:
            return
        factors, domain = parts
        self.L = _log_lower(float(claim))
        g = sp.Add(*(sp.log(a, evaluate=False) for a in factors), evaluate=False)
        G = [sp.diff(g, z) for z in self.syms]
        self.pairs = [(j, k) for j in range(d) for k in range(j, d)]
        H = [sp.diff(G[j], self.syms[k]) for j, k in self.pairs]
        self.n_h, self.n_dom = len(H), len(domain)
        self.box = arb_code(self.syms, H + domain + G, name="taylor_box")
        self.point = arb_code(self.syms, list(factors) + G, name="taylor_point")
        self.n_f = len(factors)
        c = region.constraint
        conj = [] if c is sp.true else list(c.args if isinstance(c, sp.And) else (c,))
        self.conj = arb_code(self.syms, conj, name="taylor_conjuncts") if conj else None
        self.dep = np.array([[z in p.free_symbols for z in self.syms] for p in conj],
                            dtype=bool).reshape(len(conj), d)

    def proves(self, lo, hi) -> np.ndarray:
        n = lo.shape[0]
        if not self.ok or n == 0:
            return np.zeros(n, dtype=bool)
        d = self.d
        eta = (hi - lo) / _WIDEN
        plo, phi = np.maximum(lo - eta, self.root_lo), np.minimum(hi + eta, self.root_hi)
        V = self.box.directed(*(from_floats(plo[:, j], phi[:, j]) for j in range(d)))
        V = [Batch(np.broadcast_to(v.lo, (n,)), np.broadcast_to(v.hi, (n,))) for v in V]
        Hs, dom, Gn = V[:self.n_h], V[self.n_h:self.n_h + self.n_dom], V[self.n_h + self.n_dom:]
        analytic = np.ones(n, dtype=bool)
        for v in dom:
            analytic &= v.lo > 0
        with np.errstate(all="ignore"):
            c = np.minimum(np.maximum(lo + (hi - lo) / 2.0, lo), hi)
        P = self.point.directed(*(from_floats(c[:, j], c[:, j]) for j in range(d)))
        P = [Batch(np.broadcast_to(v.lo, (n,)), np.broadcast_to(v.hi, (n,))) for v in P]
        H = {}
        for m, (j, k) in enumerate(self.pairs):
            H[j, k] = H[k, j] = Hs[m]
        Gc = P[self.n_f:]
        # Taylor bound of g~ on B
        t = Batch(np.zeros(n), np.zeros(n))
        for v in P[:self.n_f]:
            t = t + directed_log.log(v)
        D = [from_floats(lo[:, j], hi[:, j]) - from_floats(c[:, j], c[:, j]) for j in range(d)]
        r = [abs(x).hi for x in D]  # |z_j - c_j| <= r_j, rounded up
        for j in range(d):
            A = abs(Gc[j]).hi
            h = H[j, j].hi
            R = Batch(r[j], r[j])
            edge = Batch(A, A) * R + Batch(h, h) * R * R * 0.5
            top = Batch(A, A) * Batch(A, A) / Batch(-2.0 * h, -2.0 * h)
            at_end = (h >= 0) | (A >= (Batch(-h, -h) * R).hi)
            t = t + Batch(np.where(at_end, edge.lo, top.lo), np.where(at_end, edge.hi, top.hi))
            for k in range(j + 1, d):
                t = t + abs(H[j, k]) * R * Batch(r[k], r[k])
        taylor = analytic & (t.hi <= self.L)
        return (taylor | self._monotone(lo, hi, plo, phi, c, H, Gc, Gn, analytic)) \
            & ~np.isnan(lo).any(axis=1) & ~np.isnan(hi).any(axis=1)

    def _monotone(self, lo, hi, plo, phi, c, H, Gc, Gn, analytic) -> np.ndarray:
        n, d = lo.shape
        if self.conj is not None:
            try:
                T = self.conj.directed(*(from_floats(plo[:, j], phi[:, j]) for j in range(d)))
            except Unsupported:  # a conjunct outside the fast arithmetic: arb decides
                return np.zeros(n, dtype=bool)
            yes = np.stack([np.broadcast_to(v.yes, (n,)) for v in T], 1)
        else:
            yes = np.ones((n, 0), dtype=bool)
        around = (((plo < lo) | (lo <= self.root_lo)) & ((phi > hi) | (hi >= self.root_hi)))
        around = around.all(axis=1) & analytic
        dP = [from_floats(plo[:, j], phi[:, j]) - from_floats(c[:, j], c[:, j])
              for j in range(d)]
        out = np.zeros(n, dtype=bool)
        for k in range(d):
            g = Gc[k]
            for j in range(d):
                g = g + H[k, j] * dP[j]
            glo, ghi = np.maximum(g.lo, Gn[k].lo), np.minimum(g.hi, Gn[k].hi)
            feasible = yes[:, self.dep[:, k]].all(axis=1)
            up = (glo > 0) & (hi[:, k] < self.root_hi[k]) & (phi[:, k] > hi[:, k])
            down = (ghi < 0) & (lo[:, k] > self.root_lo[k]) & (plo[:, k] < lo[:, k])
            out |= feasible & (up | down)
        return out & around

    def proves_arb(self, lo, hi) -> bool:
        """Both tests on one leaf ``(lo, hi)`` (sequences of floats) in arb."""
        if not self.ok:
            return False
        d = self.d
        lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
        if np.isnan(lo).any() or np.isnan(hi).any():
            return False
        eta = (hi - lo) / _WIDEN
        plo, phi = np.maximum(lo - eta, self.root_lo), np.minimum(hi + eta, self.root_hi)
        X = [arb(float(u)).union(arb(float(v))) for u, v in zip(plo, phi, strict=True)]
        # the box values in intervals with exact arb ends (far tighter than balls on a box),
        # each then as a ball around it
        V = self.box.interval(*(ArbInterval.from_floats(float(u), float(v))
                                for u, v in zip(plo, phi, strict=True)))
        if any(v.whole or not (v.lo.is_finite() and v.hi.is_finite()) for v in V):
            return False
        V = [v.lo.union(v.hi) for v in V]
        Hs, dom, Gn = V[:self.n_h], V[self.n_h:self.n_h + self.n_dom], V[self.n_h + self.n_dom:]
        if not all(bool(v > 0) for v in dom):
            return False
        c = np.minimum(np.maximum(lo + (hi - lo) / 2.0, lo), hi)
        C = [arb(float(v)) for v in c]
        P = self.point.ball(*C)
        H = {}
        for m, (j, k) in enumerate(self.pairs):
            H[j, k] = H[k, j] = Hs[m]
        Gc = P[self.n_f:]
        t = arb(0)
        for v in P[:self.n_f]:
            if not v > 0:
                t = arb.nan()
                break
            t += v.log()
        r = [max((arb(float(hi[j])) - C[j]).abs_upper(), (C[j] - arb(float(lo[j]))).abs_upper())
             for j in range(d)]
        for j in range(d):
            A, h = Gc[j].abs_upper(), H[j, j].upper()
            if h >= 0 or A >= -h * r[j]:
                t += A * r[j] + h * r[j] * r[j] / 2
            else:
                t += A * A / (-2 * h)
            for k in range(j + 1, d):
                t += H[j, k].abs_upper() * r[j] * r[k]
        if bool(t <= self.L):
            return True
        return self._monotone_arb(lo, hi, plo, phi, X, C, H, Gc, Gn)

    def _monotone_arb(self, lo, hi, plo, phi, X, C, H, Gc, Gn) -> bool:
        d = self.d
        around = all(((plo[j] < lo[j]) or (lo[j] <= self.root_lo[j]))
                     and ((phi[j] > hi[j]) or (hi[j] >= self.root_hi[j])) for j in range(d))
        if not around:
            return False
        yes = [t.yes for t in self.conj.ball(*X)] if self.conj is not None else []
        for k in range(d):
            if not all(y for y, dep in zip(yes, self.dep[:, k], strict=True) if dep):
                continue
            g = Gc[k]
            for j in range(d):
                g = g + H[k, j] * (X[j] - C[j])
            glo, ghi = max(g.lower(), Gn[k].lower()), min(g.upper(), Gn[k].upper())
            if glo > 0 and hi[k] < self.root_hi[k] and phi[k] > hi[k]:
                return True
            if ghi < 0 and lo[k] > self.root_lo[k] and plo[k] < lo[k]:
                return True
        return False
