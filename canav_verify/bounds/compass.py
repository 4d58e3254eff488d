"""Vectorized compass search for witness points (a guide only, never a sound side; issue 21).

From a few start points at once, each step evaluates the float objective at ``x + s D`` for the
directions ``D``: every coordinate direction ``+-e_i`` and every pairwise diagonal
``+-e_i +- e_j`` (a move along a ridge such as ``q_0 = q_1``, where any single-coordinate move
loses), scaled per dimension by the step vector ``s``. A start moves to its best point that
improves the objective and keeps the float margin of the region's constraint above a small
positive value; a start with no such point halves its step. No derivative is needed, so kinks
(norms at 0, ``max``) and active constraints only slow it down. A few hundred points per step in
one call of the float evaluators: milliseconds for what a local optimiser pays 0.1 s for.

The branch and bound takes the result through the witness search's interval checks (certain
feasibility and the outward-rounded value on ``[p, p]``), as for any candidate.
"""

from __future__ import annotations

import itertools

import numpy as np

__all__ = ["compass_search", "directions"]

_MIN_MARGIN = 1e-9  # float margin kept by a move (interval-certain feasibility needs a few ulps)


def directions(d: int) -> np.ndarray:
    """The ``2 d + 2 d (d - 1)`` directions: ``+-e_i`` and ``+-e_i +- e_j`` (``i < j``)."""
    rows = []
    eye = np.eye(d)
    for i in range(d):
        rows += [eye[i], -eye[i]]
    for i, j in itertools.combinations(range(d), 2):
        for a, b in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
            rows.append(a * eye[i] + b * eye[j])
    return np.array(rows).reshape(-1, d)


def compass_search(value, margin, lo, hi, starts, step, *, iters: int = 48,
                   min_step: float = 1e-7) -> np.ndarray:
    """Improve ``starts`` (shape ``(m, d)``) by compass steps; returns the final points.

    Parameters
    ----------
    value : callable
        ``value(P) -> (n,)`` float objective to maximise (NaN: not a candidate).
    margin : callable
        ``margin(P) -> (n,)`` float margin of the constraint (``> 0`` where it holds).
    lo, hi : numpy.ndarray
        The root box (points are clipped to it).
    starts, step : numpy.ndarray
        Start points and initial step per start and dimension (same shape).
    iters : int, keyword-only
        Steps at most.
    min_step : float, keyword-only
        A start stops when its largest step falls below ``min_step`` times the root box width.
    """
    X = np.array(starts, dtype=np.float64, copy=True)
    S = np.array(step, dtype=np.float64, copy=True)
    m, d = X.shape
    if m == 0:
        return X
    D = directions(d)
    k = D.shape[0]
    with np.errstate(all="ignore"):
        fx = np.where(np.isnan(v := value(X)), -np.inf, v)
        floor = min_step * float(np.max(hi - lo))
        for _ in range(iters):
            live = S.max(axis=1) > floor
            if not live.any():
                break
            idx = np.flatnonzero(live)
            P = np.clip(X[idx, None, :] + D[None] * S[idx, None, :], lo, hi).reshape(-1, d)
            v = value(P)
            ok = np.isfinite(v) & (v > np.repeat(fx[idx], k))  # the margin only where it helps
            at = np.flatnonzero(ok)
            if at.size:
                ok[at] = margin(P[at]) > _MIN_MARGIN
            v = np.where(ok, v, -np.inf).reshape(idx.size, k)
            j = np.argmax(v, axis=1)
            best = v[np.arange(idx.size), j]
            up = best > fx[idx]
            moved = idx[up]
            X[moved] = P.reshape(idx.size, k, d)[np.flatnonzero(up), j[up]]
            fx[moved] = best[up]
            S[idx[~up]] *= 0.5
    return X
