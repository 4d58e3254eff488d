"""A box cut by a disc constraint: the vertices of a convex polygon that holds their intersection.

The region of eq 26 keeps every robot in the workspace disc: a top-level conjunct
``R^2 - ||q_i - c||^2 >= e`` (the wall's ``beta'_i0 >= epsilon``), i.e. ``q_i`` in the disc of
centre ``c`` and radius ``rho = sqrt(R^2 - e)``. An axis-aligned box of ``(q_ix, q_iy)`` that
straddles the wall reaches outside that disc, where eq 34's factors are at their cap and the
affine gradients keep growing, so a vertex bound (:mod:`.vertex`) taken at the box's corners
overestimates ``||grad beta'|| / beta'`` there (issues 16, 21).

For a convex function of ``q_i`` the max over ``box ∩ disc`` is at most the max over the
vertices of any convex polygon holding it. Here the polygon is ``box ∩ H`` with ``H`` the
half-plane ``(q - c) . n <= rho ||n||`` (rounded up), ``n`` the direction from ``c`` to the
box's centre: ``H`` holds the disc, and its line is the tangent at the arc's middle, so the
polygon reaches at most ``rho (1 / cos(a / 2) - 1)`` beyond the disc, ``a`` the angle the box
spans (2 m at the wall of paper-fig3: 1.3 cm, against up to 2 m for the corners).
The polygon's vertices are the box's corners not certainly outside ``H`` and, on each edge
with exactly one corner certainly outside, the edge's crossing with ``H``'s line, enclosed in
an interval (outward rounded): a corner kept in doubt and an enclosure of a crossing only
enlarge the polygon, so the max over its (interval) vertices still bounds the max over
``box ∩ disc``. No kept vertex means the box misses the disc.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import sympy as sp

from canav_verify.intervals.arith import Interval, const, sqrt

__all__ = ["Disc", "clipped_vertices", "discs_of"]


@dataclass(frozen=True)
class Disc:
    """``(z[dims[0]] - centre[0])^2 + (z[dims[1]] - centre[1])^2 <= radius2``.

    Attributes
    ----------
    dims : (int, int)
    centre : (float, float)
        Doubles (the conjunct's centre, exactly).
    radius2 : sympy.Rational
        Exact.
    """

    dims: tuple
    centre: tuple
    radius2: object


def _as_disc(rel, symbols) -> Disc | None:
    if isinstance(rel, sp.GreaterThan | sp.StrictGreaterThan):
        e = rel.lhs - rel.rhs
    elif isinstance(rel, sp.LessThan | sp.StrictLessThan):
        e = rel.rhs - rel.lhs
    else:
        return None
    free = sorted(e.free_symbols & set(symbols), key=symbols.index)
    if len(free) != 2 or e.free_symbols - set(symbols):
        return None
    x, y = free
    try:
        p = sp.Poly(sp.expand(e), x, y)
    except sp.PolificationFailed:
        return None
    k = -p.coeff_monomial(x**2)
    if p.total_degree() != 2 or not (k.is_Rational and k > 0) \
            or p.coeff_monomial(y**2) != -k or p.coeff_monomial(x * y) != 0:
        return None
    a, b, g = (p.coeff_monomial(m) / k for m in (x, y, 1))  # e / k = -|z|^2 + a x + b y + g
    if not all(v.is_Rational for v in (a, b, g)):
        return None
    cx, cy = a / 2, b / 2
    if sp.Rational(float(cx)) != cx or sp.Rational(float(cy)) != cy:
        return None  # a centre that is not a double: not taken (never unsound)
    r2 = g + cx**2 + cy**2
    if not r2 > 0:
        return None
    return Disc((symbols.index(x), symbols.index(y)), (float(cx), float(cy)), sp.Rational(r2))


def discs_of(constraint, symbols: Sequence[sp.Symbol]) -> tuple[Disc, ...]:
    """The top-level conjuncts of ``constraint`` that keep a pair of dimensions in a disc
    (a polynomial ``-k ||z - c||^2 + const >= 0`` of two dimensions, ``k > 0``), each pair once."""
    symbols = list(symbols)
    parts = constraint.args if isinstance(constraint, sp.And) else (constraint,)
    out, used = [], set()
    for rel in parts:
        d = _as_disc(rel, symbols)
        if d is not None and not (set(d.dims) & used):
            out.append(d)
            used |= set(d.dims)
    return tuple(out)


_CORNERS = ((0, 0), (1, 0), (1, 1), (0, 1))  # counter-clockwise; edge k joins k and k + 1


def clipped_vertices(lo, hi, disc: Disc):
    """Interval vertices of a polygon holding ``box ∩ disc`` in the disc's two dimensions.

    Parameters
    ----------
    lo, hi : numpy.ndarray, shape (n, d)
    disc : Disc

    Returns
    -------
    vlo, vhi : numpy.ndarray, shape (n, 8, 2)
        Slot ``k < 4``: corner ``k``; slot ``4 + k``: the crossing on edge ``k``.
    valid : numpy.ndarray of bool, shape (n, 8)
        The slots that are vertices (none: the box misses the disc).
    """
    i, j = disc.dims
    cx, cy = disc.centre
    X = (lo[:, i], hi[:, i])
    Y = (lo[:, j], hi[:, j])
    with np.errstate(all="ignore"):
        nx = (X[0] + (X[1] - X[0]) / 2) - cx  # any direction is sound; this one is tangent
        ny = (Y[0] + (Y[1] - Y[0]) / 2) - cy  # at the middle of the box's arc
    nx = np.where(np.isfinite(nx), nx, 0.0)
    ny = np.where(np.isfinite(ny), ny, 0.0)
    NX, NY = Interval.point(nx), Interval.point(ny)
    rho = (sqrt(const(disc.radius2)) * sqrt(NX * NX + NY * NY)).hi  # rho ||n||, rounded up
    n = len(lo)
    vlo, vhi = np.empty((n, 8, 2)), np.empty((n, 8, 2))
    valid = np.zeros((n, 8), dtype=bool)
    out = []
    for k, (a, b) in enumerate(_CORNERS):
        s = (Interval.point(X[a]) - cx) * NX + (Interval.point(Y[b]) - cy) * NY
        out.append(s.lo > rho)
        vlo[:, k] = vhi[:, k] = np.stack([X[a], Y[b]], axis=1)
        valid[:, k] = ~out[k]
    for k in range(4):
        (a0, b0), (a1, b1) = _CORNERS[k], _CORNERS[(k + 1) % 4]
        cross = out[k] != out[(k + 1) % 4]
        if a0 != a1:  # along x, at y = Y[b0]: (x - cx) nx = rho - (y - cy) ny
            fixed, far, near, c_move, c_fix, N_move, N_fix, col = Y[b0], X[a1], X[a0], cx, \
                cy, NX, NY, 0
        else:  # along y, at x = X[a0]
            fixed, far, near, c_move, c_fix, N_move, N_fix, col = X[a0], Y[b1], Y[b0], cy, \
                cx, NY, NX, 1
        t = (Interval.point(rho) - (Interval.point(fixed) - c_fix) * N_fix)
        with np.errstate(all="ignore"):
            safe = np.where(N_move.lo != 0, N_move.lo, 1.0)
            at = t / Interval.point(safe) + c_move
        e_lo, e_hi = np.minimum(near, far), np.maximum(near, far)
        ok = np.isfinite(at.lo) & np.isfinite(at.hi) & (N_move.lo != 0)
        m_lo = np.where(ok, np.clip(at.lo, e_lo, e_hi), e_lo)  # not computable: the whole
        m_hi = np.where(ok, np.clip(at.hi, e_lo, e_hi), e_hi)  # edge (sound, loose)
        vlo[:, 4 + k, col], vhi[:, 4 + k, col] = m_lo, m_hi
        vlo[:, 4 + k, 1 - col] = vhi[:, 4 + k, 1 - col] = fixed
        valid[:, 4 + k] = cross
    return vlo, vhi, valid
