"""Vertex enclosure of a norm of affine vectors weighted by scalar factors (issues 16, 21).

The form is ``f = sqrt(sum_c G_c^2)`` with every component ``G_c = sum_k a_kc(z) u_k(z)``, each
coefficient ``a_kc`` affine in the box dimensions ``z`` and each factor ``u_k`` any expression
(eq 34's ``||grad beta'|| / beta' = ||sum_k grad beta'_k u_k||`` with ``u_k = 1/Max(beta'_k,
epsilon)`` and ``grad beta'_k`` affine in ``q``). Let ``U`` be a box enclosing every
``u(z)``, ``z`` in the box ``Z``. For a fixed ``u``, ``f`` is the norm of an affine map of ``z``
(convex in ``z``); for a fixed ``z`` it is the norm of a linear map of ``u`` (convex in ``u``).
So the max of ``f`` over ``Z`` is at most the max over the vertices ``z_v`` of ``Z`` (in the
dimensions the coefficients depend on) and ``u_v`` of ``U`` of ``||sum_k a_k(z_v) u_v,k||``: fix
``u``, a convex function on a box is largest at a vertex; the max over the ``z_v`` of convex
functions of ``u`` is convex, largest at a vertex of ``U``.

The natural interval extension loses the correlation of the components (each ``|G_c|`` at its
own worst point) and of the terms inside a component. Here only the ``active`` factors whose
interval contributes most are taken at their vertices; the others stay intervals, which
encloses their vertices too, so any choice is sound. Every product and sum is outward rounded
(:mod:`canav_verify.intervals.arith`). Measured on paper-fig3's ``sup ||grad beta'||/beta'`` at
its sup (both robots on the wall, touching each other), a box of width 0.004 m: natural
enclosure f* + 0.0187, vertex enclosure f* + 0.0019, the true max of ``f`` on the box.

Where the region keeps a pair of those dimensions in a disc (the wall's ``beta'_i0 >= epsilon``,
eq 26), the pair's corners are replaced by the vertices of a polygon that holds the box's part
of the disc (:mod:`.disc_clip`): every worst box of paper-fig3 at 20k boxes straddled both
robots' walls with corners up to 2 m outside, where the factors are capped and the gradients
keep growing (bound 29.50 against the sup 28.70); with the cut the quantity converges (issues
16, 21). The bound then holds on the box's part of the region, which is what a sup needs.

The engine takes it with ``vertex=True`` (run flag ``+vertex``); the checker re-proves such
leaves by its own vertex test, in directed rounding and in arb (:mod:`canav_verify.checker.vertex`).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import sympy as sp

from canav_verify.bounds.disc_clip import Disc, clipped_vertices
from canav_verify.errors import ArgumentError
from canav_verify.intervals.arith import Interval, sqr, sqrt
from canav_verify.intervals.printer import interval_lambdify

__all__ = ["MAX_DISCS", "VertexParts", "vertex_evaluator", "vertex_parts"]


@dataclass(frozen=True)
class VertexParts:
    """``f = sqrt(sum_c (sum_k coeffs[c][k] factors[k])^2)``, coefficients affine.

    Attributes
    ----------
    factors : tuple of sympy.Expr
        The ``u_k`` (``1`` for the terms without a non-polynomial factor).
    coeffs : tuple of tuple of sympy.Expr
        ``coeffs[c][k]``: the affine coefficient of ``factors[k]`` in component ``c``.
    dims : tuple of int
        The box dimensions the coefficients depend on (their vertices are enumerated).
    """

    factors: tuple
    coeffs: tuple
    dims: tuple


def _affine(a, symbols) -> bool:
    return a.is_polynomial(*symbols) and sp.Poly(a, *symbols).total_degree() <= 1


def vertex_parts(form, symbols: Sequence[sp.Symbol]) -> VertexParts | None:
    """The :class:`VertexParts` of ``form``, or None when it is not of that shape.

    ``form`` must be ``sqrt`` of a sum of squares; each squared component is split into terms,
    each term into its polynomial factors (the coefficient, affine in ``symbols``) and the rest
    (the factor), terms with equal factors grouped. The split only regroups the terms, so the
    parts are ``form`` itself.
    """
    symbols = list(symbols)
    form = sp.sympify(form)
    if not (isinstance(form, sp.Pow) and form.exp == sp.Rational(1, 2)):
        return None
    squares = sp.Add.make_args(form.base)
    if not all(isinstance(s, sp.Pow) and s.exp == 2 for s in squares):
        return None
    factors: list = []
    rows = []
    for s in squares:
        row: dict = {}
        for term in sp.Add.make_args(s.base):
            parts = sp.Mul.make_args(term)
            a = sp.Mul(*(p for p in parts if p.is_polynomial(*symbols)))
            u = sp.Mul(*(p for p in parts if not p.is_polynomial(*symbols)))
            row[u] = row.get(u, sp.Integer(0)) + a
            if u not in factors:
                factors.append(u)
        rows.append(row)
    coeffs = tuple(tuple(sp.expand(row.get(u, sp.Integer(0))) for u in factors) for row in rows)
    if not all(_affine(a, symbols) for row in coeffs for a in row):
        return None
    dims = tuple(sorted({symbols.index(v) for row in coeffs for a in row
                         for v in a.free_symbols}))
    return VertexParts(tuple(factors), coeffs, dims)


def _column(x, n):
    return Interval(np.broadcast_to(x.lo, (n,)), np.broadcast_to(x.hi, (n,)))


MAX_DISCS = 2
"""The disc cut is taken with at most this many discs (robots): each multiplies the candidates by
up to 5 where the box's corners give 4 (three robots: 125 against 64, for 0.26 -> 0.245 on
ref-three-robots' sup ||grad beta'||/beta' at 20k boxes, at about twice the seconds)."""


def _candidates(lo, hi, dims, discs):
    """The candidate points of every box: ``(zlo, zhi)`` of shape ``(V * n, d)`` (rows
    ``v * n + i``: box ``i``, candidate ``v``), the boxes shrunk to their candidates' hull
    (``slo, shi``) and the boxes that miss a disc (``dead``).

    A dimension of ``dims`` in no disc is taken at both ends; a pair in a disc at the vertices
    of :func:`.disc_clip.clipped_vertices` (intervals), padded by repeating the first one."""
    n, d = lo.shape
    slo, shi = lo.copy(), hi.copy()
    dead = np.zeros(n, dtype=bool)
    axes = []  # per factor of the product: (columns, [(lo_k, hi_k) arrays of shape (n, cols)])
    in_disc = set()
    for disc in discs:
        vlo, vhi, valid = clipped_vertices(lo, hi, disc)
        dead |= ~valid.any(axis=1)
        order = np.argsort(~valid, axis=1, kind="stable")
        m = max(int(valid.sum(axis=1).max()), 1)
        take = order[:, :m]
        ok = np.take_along_axis(valid, take, 1)
        first = take[:, :1]
        take = np.where(ok, take, first)
        plo = np.take_along_axis(vlo, take[:, :, None], 1)
        phi = np.take_along_axis(vhi, take[:, :, None], 1)
        live = ~dead
        cols = list(disc.dims)
        for c, j in enumerate(cols):
            slo[live, j] = np.maximum(lo[live, j], plo[live, :, c].min(axis=1))
            shi[live, j] = np.minimum(hi[live, j], phi[live, :, c].max(axis=1))
        axes.append((cols, [(plo[:, k], phi[:, k]) for k in range(m)]))
        in_disc |= set(cols)
    for j in dims:
        if j not in in_disc:
            axes.append(([j], [(lo[:, [j]], lo[:, [j]]), (hi[:, [j]], hi[:, [j]])]))
    V = int(np.prod([len(a[1]) for a in axes])) if axes else 1
    zlo, zhi = np.tile(lo, (V, 1)), np.tile(hi, (V, 1))
    for v, pick in enumerate(itertools.product(*(range(len(a[1])) for a in axes))):
        rows = slice(v * n, (v + 1) * n)
        for (cols, pts), k in zip(axes, pick, strict=True):
            zlo[rows, cols], zhi[rows, cols] = pts[k]
    return zlo, zhi, V, slo, shi, dead


def vertex_evaluator(symbols: Sequence[sp.Symbol], parts: VertexParts, *, active: int = 3,
                     discs: Sequence[Disc] = ()):
    """``upper(lo, hi) -> hi_f``: the vertex bound of ``f`` on each box (shape ``(n,)``).

    Parameters
    ----------
    symbols : sequence of sympy.Symbol
        The box dimensions, in order.
    parts : VertexParts
    active : int, keyword-only
        How many factors (per box, those whose interval contributes most at the box's first
        vertex) are taken at their vertices; the others enter as intervals.
    discs : sequence of Disc, keyword-only
        Disc constraints of the region (:func:`.disc_clip.discs_of`): a pair of ``parts.dims``
        in one is taken at the vertices of a polygon holding the box's part of the disc
        instead of the box's corners (the bound then holds on the box's part of the region
        only, which is all a sup over the region needs).
    """
    if isinstance(active, bool) or not isinstance(active, int) or not 0 <= active <= 8:
        raise ArgumentError(f"active: must be an integer in [0, 8], got {active!r}")
    symbols = list(symbols)
    d, K, C = len(symbols), len(parts.factors), len(parts.coeffs)
    discs = tuple(c for c in discs if set(c.dims) <= set(parts.dims))
    discs = discs if len(discs) <= MAX_DISCS else ()
    u_fn = interval_lambdify(symbols, list(parts.factors), name="vertex_factors")
    a_fn = interval_lambdify(symbols, [a for row in parts.coeffs for a in row],
                             name="vertex_coeffs")
    m = min(active, K)

    def upper(lo, hi):
        lo = np.asarray(lo, dtype=np.float64)
        hi = np.asarray(hi, dtype=np.float64)
        n = lo.shape[0]
        zlo, zhi, V, slo, shi, dead = _candidates(lo, hi, parts.dims, discs)
        U = [_column(u, n) for u in u_fn(*(Interval(slo[:, j], shi[:, j]) for j in range(d)))]
        ulo = np.stack([u.lo for u in U], 1)
        uhi = np.stack([u.hi for u in U], 1)
        A = [_column(a, V * n) for a in a_fn(*(Interval(zlo[:, j], zhi[:, j])
                                               for j in range(d)))]  # A[c * K + k]
        alo = np.stack([a.lo for a in A], 1).reshape(V * n, C, K)
        ahi = np.stack([a.hi for a in A], 1).reshape(V * n, C, K)
        # the factors whose intervals weigh most, over every candidate
        mag = np.maximum(np.abs(alo), np.abs(ahi)).reshape(V, n, C, K).max(axis=(0, 2))
        with np.errstate(invalid="ignore"):
            score = np.nan_to_num((uhi - ulo) * mag, nan=np.inf)
        act = np.argsort(-score, axis=1, kind="stable")[:, :m]
        free = np.ones((n, K), dtype=bool)
        np.put_along_axis(free, act, False, axis=1)
        flo, fhi = np.tile(np.where(free, ulo, 0.0), (V, 1)), np.tile(np.where(free, uhi, 0.0),
                                                                       (V, 1))
        actV = np.tile(act, (V, 1))
        rest, a_act = [], []
        for c in range(C):
            g = Interval(np.zeros(V * n), np.zeros(V * n))
            for k in range(K):
                g = g + Interval(alo[:, c, k], ahi[:, c, k]) * Interval(flo[:, k], fhi[:, k])
            rest.append(g)
            a_act.append([Interval(np.take_along_axis(alo[:, c], actV[:, [i]], 1)[:, 0],
                                   np.take_along_axis(ahi[:, c], actV[:, [i]], 1)[:, 0])
                          for i in range(m)])
        u_ends = [(np.tile(np.take_along_axis(ulo, act[:, [i]], 1)[:, 0], V),
                   np.tile(np.take_along_axis(uhi, act[:, [i]], 1)[:, 0], V)) for i in range(m)]
        best = np.full(V * n, -np.inf)
        for ubits in itertools.product((0, 1), repeat=m):
            u = [Interval(e[b], e[b]) for e, b in zip(u_ends, ubits, strict=True)]
            s = Interval(np.zeros(V * n), np.zeros(V * n))
            for c in range(C):
                g = rest[c]
                for i in range(m):
                    g = g + a_act[c][i] * u[i]
                s = s + sqr(g)
            best = np.maximum(best, sqrt(s).hi)
        return np.where(dead, -np.inf, best.reshape(V, n).max(axis=0))

    return upper
