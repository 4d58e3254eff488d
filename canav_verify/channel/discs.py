"""Conservative discs: smallest enclosing discs of cells and discs, made sound, and their merging.

A virtual obstacle is replaced by a disc that provably contains it. The centre comes from a
second-order cone program (cvxpy): minimise ``t`` subject to ``||c - p|| <= t`` for the corners
``p`` of the cells and ``||c - c_k|| + r_k <= t`` for the discs ``(c_k, r_k)`` it must contain.
The solver's answer is a floating-point result, not a proof (DESIGN 4), so only its centre is
kept: the radius is recomputed as the maximum distance from that centre to every corner and disc
rim, rounded up (:func:`~canav_verify.channel.geometry.round_up`). Any centre gives a sound disc;
the solver only makes it small. Enclosing the corners encloses their convex hull, hence the cells.

Several groups are solved in one batched SOCP (their objectives are separable, so the sum of the
radii is minimal exactly when each radius is).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from canav_verify.channel.geometry import REL_MARGIN, round_up

__all__ = ["Piece", "enclosing_discs", "overlaps"]


@dataclass(frozen=True, eq=False)
class Piece:
    """What a disc must contain: corner points and/or discs.

    Attributes
    ----------
    points : numpy.ndarray, shape (n, 2)
        Points (cell corners); may be empty.
    discs : numpy.ndarray, shape (m, 3)
        Discs ``(cx, cy, r)``; may be empty.
    """

    points: np.ndarray
    discs: np.ndarray

    @staticmethod
    def concat(pieces) -> Piece:
        """The union of several pieces."""
        pts = [p.points for p in pieces if p.points.size]
        dsc = [p.discs for p in pieces if p.discs.size]
        return Piece(np.concatenate(pts) if pts else np.zeros((0, 2)),
                     np.concatenate(dsc) if dsc else np.zeros((0, 3)))


def _hull(points: np.ndarray) -> np.ndarray:
    if len(points) <= 4:
        return points
    try:
        return points[ConvexHull(points).vertices]
    except QhullError:  # degenerate (collinear) point sets: keep them all
        return points


def sound_radius(center, piece: Piece) -> float:
    """Radius of the disc at ``center`` that contains ``piece``, rounded up (sound)."""
    cx, cy = center
    r = 0.0
    if piece.points.size:
        r = max(r, float(round_up(np.hypot(piece.points[:, 0] - cx,
                                           piece.points[:, 1] - cy)).max()))
    if piece.discs.size:
        d = round_up(np.hypot(piece.discs[:, 0] - cx, piece.discs[:, 1] - cy))
        r = max(r, float(round_up(d + piece.discs[:, 2]).max()))
    return r


def _fallback_center(piece: Piece) -> tuple[float, float]:
    lo, hi = [], []
    if piece.points.size:
        lo.append(piece.points.min(axis=0))
        hi.append(piece.points.max(axis=0))
    if piece.discs.size:
        lo.append((piece.discs[:, :2] - piece.discs[:, 2:3]).min(axis=0))
        hi.append((piece.discs[:, :2] + piece.discs[:, 2:3]).max(axis=0))
    c = (np.min(lo, axis=0) + np.max(hi, axis=0)) / 2.0
    return float(c[0]), float(c[1])


def enclosing_discs(pieces) -> list[tuple[tuple[float, float], float]]:
    """Sound, near-smallest enclosing disc ``((cx, cy), r)`` of each piece.

    Pieces that are one disc are returned unchanged; the others are solved together in one SOCP
    (CLARABEL), in coordinates relative to each piece's bounding-box centre. A failed or
    inaccurate solve falls back to that centre; the radius is always recomputed soundly.
    """
    pieces = list(pieces)
    out: list = [None] * len(pieces)
    todo = []
    for i, p in enumerate(pieces):
        if p.points.size == 0 and len(p.discs) == 1:
            cx, cy, r = (float(v) for v in p.discs[0])
            out[i] = ((cx, cy), r)
        else:
            todo.append(i)
    if todo:
        centers = _solve_socp([pieces[i] for i in todo])
        for i, c in zip(todo, centers, strict=True):
            out[i] = (c, sound_radius(c, pieces[i]))
    return out


def _solve_socp(pieces) -> list[tuple[float, float]]:
    import cvxpy as cp  # heavy: cvxpy (~0.7 s), only when cells need an enclosing disc

    refs = np.array([_fallback_center(p) for p in pieces])
    pts, pidx, dsc, didx = [], [], [], []
    for g, p in enumerate(pieces):
        if p.points.size:
            h = _hull(p.points) - refs[g]
            pts.append(h)
            pidx.append(np.full(len(h), g))
        if p.discs.size:
            d = p.discs.copy()
            d[:, :2] -= refs[g]
            dsc.append(d)
            didx.append(np.full(len(d), g))
    G = len(pieces)
    C = cp.Variable((G, 2))
    t = cp.Variable(G)
    cons = []
    if pts:
        P = np.concatenate(pts)
        ip = np.concatenate(pidx)
        cons.append(cp.norm(P - C[ip, :], 2, axis=1) <= t[ip])
    if dsc:
        Dm = np.concatenate(dsc)
        idd = np.concatenate(didx)
        cons.append(cp.norm(Dm[:, :2] - C[idd, :], 2, axis=1) + Dm[:, 2] <= t[idd])
    prob = cp.Problem(cp.Minimize(cp.sum(t)), cons)
    try:
        prob.solve(solver=cp.CLARABEL)
        ok = prob.status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) and C.value is not None
    except cp.error.SolverError:
        ok = False
    if not ok or not np.all(np.isfinite(C.value)):
        return [tuple(map(float, r)) for r in refs]
    cen = refs + C.value
    return [(float(a), float(b)) for a, b in cen]


def overlaps(c1, r1, c2, r2):
    """Whether discs intersect or touch, elementwise (a relative margin: near-touching counts).

    ``c1``, ``c2`` have shape ``(..., 2)``; returns a bool array.
    """
    c1 = np.asarray(c1, dtype=float)
    c2 = np.asarray(c2, dtype=float)
    d = np.hypot(c1[..., 0] - c2[..., 0], c1[..., 1] - c2[..., 1])
    return d <= (np.asarray(r1) + np.asarray(r2)) * (1.0 + REL_MARGIN)
