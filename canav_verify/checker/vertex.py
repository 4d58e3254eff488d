"""The checker's own vertex test of a sup leaf: ``f <= claim`` from the vertices of the box.

For ``f = sqrt(sum_c G_c^2)`` with ``G_c = sum_k a_kc(z) u_k(z)``, every ``a_kc`` affine in the
box dimensions (eq 34's ``||sum_k grad beta'_k / Max(beta'_k, epsilon)||``): for a fixed ``u``
``f`` is the norm of an affine map of ``z``, convex in ``z``; for a fixed ``z`` the norm of a
linear map of ``u``, convex in ``u``. With ``U`` a box enclosing ``u`` on the leaf, the max of
``f`` on the leaf is at most the max over the leaf's vertices (in the dimensions the ``a``
depend on) and ``U``'s vertices; factors left as intervals enclose their vertices too. Where a
pair of those dimensions is held in a disc by the region (the wall, eq 26), the pair's corners
are replaced by the vertices of a polygon that holds the leaf's part of the disc
(:mod:`.disc_clip`; issues 16, 21), and ``U`` is taken on the hull of those vertices: the bound
then holds on the leaf's part of the region, which is what a ``BOUNDED`` leaf claims. The
checker splits its own expression of the quantity and takes the discs from its own region
(nothing from the engine), encloses ``U`` and the coefficients at each candidate and compares
each candidate's square with the claim's square rounded the weaker way: a batch of leaves in
directed rounding (:mod:`.directed`, the fast path) or one leaf in intervals with exact arb end
points (:mod:`.arb_endpoints`, the arb path).
"""

from __future__ import annotations

import itertools

import numpy as np
import sympy as sp
from flint import arb

from canav_verify.checker.arb_code import arb_code
from canav_verify.checker.arb_endpoints import ArbInterval
from canav_verify.checker.directed import Batch, const, from_floats
from canav_verify.checker.disc_clip import clip_arb, clip_directed, wall_discs

__all__ = ["VertexTest", "split_norm"]

_ACTIVE = 3  # factors taken at their vertices (the rest as intervals: any choice is sound)


def split_norm(form, syms):
    """``(factors, coeffs)`` with ``form = sqrt(sum_c (sum_k coeffs[c][k] factors[k])^2)`` and
    every coefficient affine in ``syms``, or None. The terms of each component are only
    regrouped by their non-polynomial factors."""
    form = sp.sympify(form)
    if not (isinstance(form, sp.Pow) and form.exp == sp.Rational(1, 2)):
        return None
    factors, rows = [], []
    for sq in sp.Add.make_args(form.base):
        if not (isinstance(sq, sp.Pow) and sq.exp == 2):
            return None
        row = {}
        for term in sp.Add.make_args(sq.base):
            fs = sp.Mul.make_args(term)
            poly = sp.Mul(*(f for f in fs if f.is_polynomial(*syms)))
            u = sp.Mul(*(f for f in fs if not f.is_polynomial(*syms)))
            row[u] = row.get(u, sp.Integer(0)) + poly
            if u not in factors:
                factors.append(u)
        rows.append(row)
    coeffs = [[sp.expand(r.get(u, sp.Integer(0))) for u in factors] for r in rows]
    for a in itertools.chain.from_iterable(coeffs):
        if not (a.is_polynomial(*syms) and sp.Poly(a, *syms).total_degree() <= 1):
            return None
    return factors, coeffs


def _candidates(lo, hi, dims, discs):
    """Every leaf's candidate points ``(zlo, zhi)``, shape ``(V * n, d)`` (row ``v * n + i``),
    the leaves shrunk to their candidates' hull and the leaves that miss a disc."""
    n, d = lo.shape
    slo, shi = lo.copy(), hi.copy()
    dead = np.zeros(n, dtype=bool)
    axes, covered = [], set()
    for disc in discs:
        vlo, vhi, valid = clip_directed(lo, hi, disc)
        dead |= ~valid.any(axis=1)
        m = max(int(valid.sum(axis=1).max()), 1)
        take = np.argsort(~valid, axis=1, kind="stable")[:, :m]
        take = np.where(np.take_along_axis(valid, take, 1), take, take[:, :1])
        plo = np.take_along_axis(vlo, take[:, :, None], 1)
        phi = np.take_along_axis(vhi, take[:, :, None], 1)
        with np.errstate(invalid="ignore"):
            for c, j in enumerate(disc.dims):
                slo[:, j] = np.where(dead, lo[:, j], np.maximum(lo[:, j], plo[:, :, c].min(1)))
                shi[:, j] = np.where(dead, hi[:, j], np.minimum(hi[:, j], phi[:, :, c].max(1)))
        axes.append((list(disc.dims), [(plo[:, k], phi[:, k]) for k in range(m)]))
        covered |= set(disc.dims)
    for j in dims:
        if j not in covered:
            axes.append(([j], [(lo[:, [j]], lo[:, [j]]), (hi[:, [j]], hi[:, [j]])]))
    V = int(np.prod([len(a[1]) for a in axes]))
    zlo, zhi = np.tile(lo, (V, 1)), np.tile(hi, (V, 1))
    for v, pick in enumerate(itertools.product(*(range(len(a[1])) for a in axes))):
        for (cols, pts), k in zip(axes, pick, strict=True):
            zlo[v * n:(v + 1) * n, cols], zhi[v * n:(v + 1) * n, cols] = pts[k]
    return zlo, zhi, V, slo, shi, dead


class VertexTest:
    """``proves(lo, hi) -> bool array`` (directed rounding) and ``proves_arb(lo, hi) -> bool``
    (one leaf, exact arb end points): ``f <= claim`` on each leaf's part of the region by the
    vertex bound, the wall's discs of ``constraint`` cut off (:mod:`.disc_clip`)."""

    def __init__(self, form, syms, claim: float, constraint=sp.true):
        self.syms = list(syms)
        self.claim = float(claim)
        sp_parts = split_norm(form, self.syms)
        self.ok = sp_parts is not None and self.claim >= 0
        if not self.ok:
            return
        factors, coeffs = sp_parts
        self.K, self.C = len(factors), len(coeffs)
        self.dims = sorted({self.syms.index(v) for row in coeffs for a in row
                            for v in a.free_symbols})
        self.discs = tuple(c for c in wall_discs(constraint, self.syms)
                           if set(c.dims) <= set(self.dims))
        self.U = arb_code(self.syms, factors, name="vertex_u")
        self.A = arb_code(self.syms, [a for row in coeffs for a in row], name="vertex_a")
        self.nonzero = [[k for k in range(self.K) if row[k] != 0] for row in coeffs]

    def proves(self, lo, hi) -> np.ndarray:
        n = lo.shape[0]
        if not self.ok or n == 0:
            return np.zeros(n, dtype=bool)
        ok = self._proves(lo, hi, self.discs)
        if self.discs and not ok.all():  # the box's own corners where the cut did not prove
            ok[~ok] = self._proves(lo[~ok], hi[~ok], ())
        return ok

    def _proves(self, lo, hi, discs) -> np.ndarray:
        n, d = lo.shape
        K, C, m = self.K, self.C, min(_ACTIVE, self.K)
        zlo, zhi, V, slo, shi, dead = _candidates(lo, hi, self.dims, discs)
        U = [Batch(*(np.broadcast_to(np.asarray(e, np.float64), (n,)) for e in (u.lo, u.hi)))
             for u in self.U.directed(*(from_floats(slo[:, j], shi[:, j]) for j in range(d)))]
        ulo, uhi = np.stack([u.lo for u in U], 1), np.stack([u.hi for u in U], 1)
        A = self.A.directed(*(from_floats(zlo[:, j], zhi[:, j]) for j in range(d)))
        alo = np.stack([np.broadcast_to(a.lo, (V * n,)) for a in A], 1).reshape(V * n, C, K)
        ahi = np.stack([np.broadcast_to(a.hi, (V * n,)) for a in A], 1).reshape(V * n, C, K)
        with np.errstate(invalid="ignore"):
            mag = np.maximum(abs(alo), abs(ahi)).reshape(V, n, C, K).max(axis=(0, 2))
            score = np.nan_to_num((uhi - ulo) * mag, nan=np.inf)  # weigh most: at vertices
        act = np.argsort(-score, axis=1, kind="stable")[:, :m]
        free = np.ones((n, K), dtype=bool)
        np.put_along_axis(free, act, False, axis=1)
        flo = np.tile(np.where(free, ulo, 0.0), (V, 1))
        fhi = np.tile(np.where(free, uhi, 0.0), (V, 1))
        actV = np.tile(act, (V, 1))
        zero = np.zeros(V * n)
        rest, a_act = [], []
        for c in range(C):
            g = Batch(zero, zero)
            for k in range(K):
                g = g + Batch(alo[:, c, k], ahi[:, c, k]) * Batch(flo[:, k], fhi[:, k])
            rest.append(g)
            a_act.append([Batch(np.take_along_axis(alo[:, c], actV[:, [i]], 1)[:, 0],
                                np.take_along_axis(ahi[:, c], actV[:, [i]], 1)[:, 0])
                          for i in range(m)])
        ends = [(np.tile(np.take_along_axis(ulo, act[:, [i]], 1)[:, 0], V),
                 np.tile(np.take_along_axis(uhi, act[:, [i]], 1)[:, 0], V)) for i in range(m)]
        t = const(self.claim) * const(self.claim)  # claim^2, compared with its lower end
        ok = np.ones(V * n, dtype=bool)
        for ubits in itertools.product((0, 1), repeat=m):
            s = Batch(zero, zero)
            for c in range(C):
                g = rest[c]
                for i, b in enumerate(ubits):
                    g = g + a_act[c][i] * Batch(ends[i][b], ends[i][b])
                s = s + g.sqr()
            ok &= s.hi <= t.lo
        return ok.reshape(V, n).all(axis=0) | dead

    def proves_arb(self, lo, hi) -> bool:
        """The same test on one leaf in intervals with exact arb end points."""
        return self.ok and (self._proves_arb(lo, hi, self.discs)
                            or bool(self.discs) and self._proves_arb(lo, hi, ()))

    def _proves_arb(self, lo, hi, discs) -> bool:
        box = [ArbInterval.from_floats(a, b) for a, b in zip(lo, hi, strict=True)]
        axes, covered, shrunk = [], set(), list(box)
        for disc in discs:
            pts = clip_arb(lo, hi, disc)
            if not pts:
                return True  # the leaf misses the disc: nothing of the region to bound
            for c, j in enumerate(disc.dims):
                a = min((p[c].lo for p in pts), key=float)
                b = max((p[c].hi for p in pts), key=float)
                shrunk[j] = ArbInterval(a if a > box[j].lo else box[j].lo,
                                        b if b < box[j].hi else box[j].hi)
            axes.append((disc.dims, pts))
            covered |= set(disc.dims)
        for j in self.dims:
            if j not in covered:
                axes.append(((j,), [(ArbInterval.from_floats(lo[j], lo[j]),),
                                    (ArbInterval.from_floats(hi[j], hi[j]),)]))
        U = list(self.U.interval(*shrunk))
        if any(u.whole for u in U):
            return False
        K, C = self.K, self.C
        t = arb(self.claim) * arb(self.claim)
        limit = t.lower()
        cands = []
        for pick in itertools.product(*(range(len(a[1])) for a in axes)):
            z = list(box)
            for (cols, pts), k in zip(axes, pick, strict=True):
                for c, j in enumerate(cols):
                    z[j] = pts[k][c]
            A = list(self.A.interval(*z))
            if any(a.whole for a in A):
                return False
            cands.append(A)
        # the factors whose intervals weigh most, over every candidate (any choice is sound)
        mag = [max(max(abs(float(A[c * K + k].lo)), abs(float(A[c * K + k].hi)))
                   for A in cands for c in range(C)) for k in range(K)]
        score = [float(U[k].hi - U[k].lo) * mag[k] for k in range(K)]
        act = sorted(range(K), key=lambda k: -score[k])[:min(_ACTIVE, K)]
        ends_of = [(ArbInterval(U[k].lo, U[k].lo), ArbInterval(U[k].hi, U[k].hi)) for k in act]
        for A in cands:
            rest = []  # per component: the factors left as intervals (the same for every end)
            for c in range(C):
                g = ArbInterval(arb(0), arb(0))
                for k in self.nonzero[c]:
                    if k not in act:
                        g = g + A[c * K + k] * U[k]
                rest.append(g)
            for ends in itertools.product((0, 1), repeat=len(act)):
                s = ArbInterval(arb(0), arb(0))
                for c in range(C):
                    g = rest[c]
                    for i, (k, e) in enumerate(zip(act, ends, strict=True)):
                        if k in self.nonzero[c]:
                            g = g + A[c * K + k] * ends_of[i][e]
                    s = s + g * g  # its upper end is that of g^2
                if s.whole or not s.hi <= limit:
                    return False
        return True
