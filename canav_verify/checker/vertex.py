"""The checker's own vertex test of a sup leaf: ``f <= claim`` from the vertices of the box.

For ``f = sqrt(sum_c G_c^2)`` with ``G_c = sum_k a_kc(z) u_k(z)``, every ``a_kc`` affine in the
box dimensions (eq 34's ``||sum_k grad beta'_k / Max(beta'_k, epsilon)||``): for a fixed ``u``
``f`` is the norm of an affine map of ``z``, convex in ``z``; for a fixed ``z`` the norm of a
linear map of ``u``, convex in ``u``. With ``U`` a box enclosing ``u`` on the leaf, the max of
``f`` on the leaf is at most the max over the leaf's vertices (in the dimensions the ``a``
depend on) and ``U``'s vertices; factors left as intervals enclose their vertices too. The
checker splits its own expression of the quantity (nothing from the engine), encloses ``U`` and
the coefficients at each vertex in directed rounding (:mod:`.directed`) and compares each
candidate's square with the claim's square rounded the weaker way. Fast path only: a leaf it
does not decide goes on to arb (natural, mean-value, refinement), which has no vertex test.
"""

from __future__ import annotations

import itertools

import numpy as np
import sympy as sp

from canav_verify.checker.arb_code import arb_code
from canav_verify.checker.directed import Batch, const, from_floats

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


class VertexTest:
    """``proves(lo, hi) -> bool array``: ``f <= claim`` on each box by the vertex bound."""

    def __init__(self, form, syms, claim: float):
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
        self.U = arb_code(self.syms, factors, name="vertex_u")
        self.A = arb_code(self.syms, [a for row in coeffs for a in row], name="vertex_a")

    def proves(self, lo, hi) -> np.ndarray:
        n, d = lo.shape
        if not self.ok or n == 0:
            return np.zeros(n, dtype=bool)
        K, C, m = self.K, self.C, min(_ACTIVE, self.K)
        U = [Batch(*(np.broadcast_to(np.asarray(e, np.float64), (n,)) for e in (u.lo, u.hi)))
             for u in self.U.directed(*(from_floats(lo[:, j], hi[:, j]) for j in range(d)))]
        ulo, uhi = np.stack([u.lo for u in U], 1), np.stack([u.hi for u in U], 1)
        bits = np.array(list(itertools.product((0, 1), repeat=len(self.dims))), dtype=bool)
        V = len(bits)
        zlo, zhi = np.tile(lo, (V, 1)), np.tile(hi, (V, 1))
        for col, j in enumerate(self.dims):
            zlo[:, j] = zhi[:, j] = np.where(np.repeat(bits[:, col], n), zhi[:, j], zlo[:, j])
        A = self.A.directed(*(from_floats(zlo[:, j], zhi[:, j]) for j in range(d)))
        alo = np.stack([np.broadcast_to(a.lo, (V * n,)) for a in A], 1).reshape(V * n, C, K)
        ahi = np.stack([np.broadcast_to(a.hi, (V * n,)) for a in A], 1).reshape(V * n, C, K)
        with np.errstate(invalid="ignore"):
            score = np.nan_to_num((uhi - ulo) * np.maximum(abs(alo[:n]), abs(ahi[:n])).max(1),
                                  nan=np.inf)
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
        return ok.reshape(V, n).all(axis=0)
