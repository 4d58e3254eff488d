"""The checker's own cut of a leaf by the region's disc conjuncts (the wall of eq 26).

A top-level conjunct ``-k ||(z_i, z_j) - c||^2 + const >= 0`` (``k > 0``, two dimensions)
keeps ``(z_i, z_j)`` in a disc of centre ``c`` and squared radius ``r2``. The part of a leaf
inside it lies in ``box ∩ H``, ``H = {(p - c) . n <= rho}`` with ``rho >= sqrt(r2) ||n||``
(rounded up, so ``H`` holds the disc) for any ``n``; the checker takes ``n`` from ``c`` to the
leaf's centre. ``box ∩ H`` is a convex polygon: the corners not certainly outside ``H`` and,
on each edge with exactly one corner certainly outside, an enclosure of the edge's crossing
with ``H``'s line. A convex function's max over the leaf's part of the disc is at most its max
over these (interval) vertices; none means the leaf misses the disc.

Two arithmetics, each its own code: a batch of leaves in directed rounding
(:mod:`.directed`), and one leaf in intervals with exact arb end points (:mod:`.arb_endpoints`).
Nothing here comes from the engine (:mod:`canav_verify.bounds.disc_clip` is its side).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np
import sympy as sp
from flint import arb

from canav_verify.checker.arb_endpoints import ArbInterval
from canav_verify.checker.directed import Batch, const, from_floats, rat

__all__ = ["WallDisc", "clip_arb", "clip_directed", "wall_discs"]


@dataclass(frozen=True)
class WallDisc:
    """``(z[i] - cx)^2 + (z[j] - cy)^2 <= r2``: ``dims = (i, j)``, ``centre`` doubles (exact),
    ``r2`` a Fraction."""

    dims: tuple
    centre: tuple
    r2: Fraction


def _disc(rel, syms) -> WallDisc | None:
    if isinstance(rel, sp.GreaterThan | sp.StrictGreaterThan):
        e = rel.lhs - rel.rhs
    elif isinstance(rel, sp.LessThan | sp.StrictLessThan):
        e = rel.rhs - rel.lhs
    else:
        return None
    if not e.free_symbols or not e.free_symbols <= set(syms) or len(e.free_symbols) != 2:
        return None
    x, y = sorted(e.free_symbols, key=syms.index)
    try:
        p = sp.Poly(sp.expand(e), x, y)
    except sp.PolificationFailed:
        return None
    coeff = {m: p.coeff_monomial(m) for m in (x**2, y**2, x * y, x, y, 1)}
    k = -coeff[x**2]
    if p.total_degree() != 2 or not all(v.is_Rational for v in coeff.values()) or not k > 0 \
            or coeff[y**2] != -k or coeff[x * y] != 0:
        return None
    cx, cy = coeff[x] / (2 * k), coeff[y] / (2 * k)
    r2 = coeff[1] / k + cx**2 + cy**2
    if not (r2 > 0 and sp.Rational(float(cx)) == cx and sp.Rational(float(cy)) == cy):
        return None
    return WallDisc((syms.index(x), syms.index(y)), (float(cx), float(cy)),
                    Fraction(int(r2.p), int(r2.q)))


def wall_discs(constraint, syms) -> tuple[WallDisc, ...]:
    """The region's top-level disc conjuncts, each pair of dimensions once."""
    syms = list(syms)
    parts = constraint.args if isinstance(constraint, sp.And) else (constraint,)
    out, used = [], set()
    for rel in parts:
        d = _disc(rel, syms)
        if d is not None and not set(d.dims) & used:
            out.append(d)
            used |= set(d.dims)
    return tuple(out)


_CORNERS = ((0, 0), (1, 0), (1, 1), (0, 1))  # counter-clockwise; edge k joins k and k + 1


def clip_directed(lo, hi, disc: WallDisc):
    """A batch of leaves: ``(vlo, vhi, valid)``, shapes ``(n, 8, 2)`` and ``(n, 8)`` (slots
    0-3 the corners, 4-7 the edges' crossings)."""
    i, j = disc.dims
    cx, cy = disc.centre
    X, Y = (lo[:, i], hi[:, i]), (lo[:, j], hi[:, j])
    with np.errstate(all="ignore"):
        n_ = [np.nan_to_num(a[0] + (a[1] - a[0]) / 2 - c, nan=0.0, posinf=0.0, neginf=0.0)
              for a, c in ((X, cx), (Y, cy))]
    NX, NY = const(n_[0]), const(n_[1])
    rho = (rat(disc.r2.numerator, disc.r2.denominator).sqrt()
           * (NX.sqr() + NY.sqr()).sqrt()).hi
    n = len(lo)
    vlo, vhi = np.empty((n, 8, 2)), np.empty((n, 8, 2))
    valid = np.zeros((n, 8), dtype=bool)
    out = []
    for k, (a, b) in enumerate(_CORNERS):
        s = (from_floats(X[a], X[a]) - cx) * NX + (from_floats(Y[b], Y[b]) - cy) * NY
        out.append(s.lo > rho)
        vlo[:, k, 0] = vhi[:, k, 0] = X[a]
        vlo[:, k, 1] = vhi[:, k, 1] = Y[b]
        valid[:, k] = ~out[k]
    for k in range(4):
        (a0, b0), (a1, b1) = _CORNERS[k], _CORNERS[(k + 1) % 4]
        if a0 != a1:  # along the first dimension, the second fixed
            fixed, near, far, cm, cf, NM, NF, col = Y[b0], X[a0], X[a1], cx, cy, NX, NY, 0
        else:
            fixed, near, far, cm, cf, NM, NF, col = X[a0], Y[b0], Y[b1], cy, cx, NY, NX, 1
        at = (Batch(rho, rho) - (from_floats(fixed, fixed) - cf) * NF) / NM + cm
        e_lo, e_hi = np.minimum(near, far), np.maximum(near, far)
        ok = np.isfinite(at.lo) & np.isfinite(at.hi) & (NM.lo != 0)
        with np.errstate(invalid="ignore"):
            vlo[:, 4 + k, col] = np.where(ok, np.clip(at.lo, e_lo, e_hi), e_lo)
            vhi[:, 4 + k, col] = np.where(ok, np.clip(at.hi, e_lo, e_hi), e_hi)
        vlo[:, 4 + k, 1 - col] = vhi[:, 4 + k, 1 - col] = fixed
        valid[:, 4 + k] = out[k] != out[(k + 1) % 4]
    return vlo, vhi, valid


def _ai(v: float) -> ArbInterval:
    return ArbInterval(arb(float(v)), arb(float(v)))


def clip_arb(lo, hi, disc: WallDisc) -> list:
    """One leaf (sequences of doubles): the polygon's vertices as ``(ArbInterval, ArbInterval)``
    pairs (an empty list: the leaf misses the disc)."""
    i, j = disc.dims
    cx, cy = disc.centre
    X, Y = (float(lo[i]), float(hi[i])), (float(lo[j]), float(hi[j]))
    nx, ny = X[0] + (X[1] - X[0]) / 2 - cx, Y[0] + (Y[1] - Y[0]) / 2 - cy
    r = arb(disc.r2.numerator) / arb(disc.r2.denominator)
    rho = (r.sqrt() * (arb(nx) * arb(nx) + arb(ny) * arb(ny)).sqrt()).upper()  # rho ||n||, up
    out, pts = [], []
    for a, b in _CORNERS:
        s = (_ai(X[a]) - _ai(cx)) * _ai(nx) + (_ai(Y[b]) - _ai(cy)) * _ai(ny)
        out.append(bool(s.lo > rho))
        if not out[-1]:
            pts.append((_ai(X[a]), _ai(Y[b])))
    for k in range(4):
        if out[k] == out[(k + 1) % 4]:
            continue
        (a0, b0), (a1, b1) = _CORNERS[k], _CORNERS[(k + 1) % 4]
        if a0 != a1:
            fixed, near, far, cm, cf, nm, nf = Y[b0], X[a0], X[a1], cx, cy, nx, ny
        else:
            fixed, near, far, cm, cf, nm, nf = X[a0], Y[b0], Y[b1], cy, cx, ny, nx
        e_lo, e_hi = arb(min(near, far)), arb(max(near, far))
        if nm == 0:
            m = ArbInterval(e_lo, e_hi)  # not computable: the whole edge (sound, loose)
        else:
            at = (ArbInterval(rho, rho) - (_ai(fixed) - _ai(cf)) * _ai(nf)) / _ai(nm) + _ai(cm)
            if at.whole:
                m = ArbInterval(e_lo, e_hi)
            else:
                a_lo = e_hi if at.lo > e_hi else (e_lo if at.lo < e_lo else at.lo)
                a_hi = e_lo if at.hi < e_lo else (e_hi if at.hi > e_hi else at.hi)
                m = ArbInterval(a_lo, a_hi)
        fx = _ai(fixed)
        pts.append((m, fx) if a0 != a1 else (fx, m))
    return pts
