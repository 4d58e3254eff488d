"""Vectorized compass search for witness points (a guide only, never a sound side; issue 21).

From a few start points at once, each step evaluates the float objective at ``x + s D`` for the
directions ``D``: every coordinate direction ``+-e_i`` and every pairwise diagonal
``+-e_i +- e_j`` (a move along a ridge such as ``q_0 = q_1``, where any single-coordinate move
loses), scaled per dimension by the step vector ``s``. A start moves to its best point that
improves the objective and keeps the float margin of the region's constraint above a small
positive value; a start with no such point halves its step. No derivative is needed, so kinks
(norms at 0, ``max``) and active constraints only slow it down. A few hundred points per step in
one call of the float evaluators: milliseconds for what a local optimiser pays 0.1 s for.

Two additions (round 6) for the sups of the paper, which sit on curved boundaries (a robot on
the workspace circle) and on ridges (two robots together, where ``||q_0 - q_1||`` has a kink):

* *restoration*: given the region's relational conjuncts ``e_k >= 0`` (``relations``), a trial
  point that violates one is moved back by Newton steps along the conjunct's forward-difference
  gradient at the start (a few rounds, to a small positive margin), so that a move slides along
  the boundary instead of leaving the region;
* *pattern moves* (Hooke and Jeeves): after a successful step the same displacement, scaled by
  ``pattern`` (e.g. 1, 2, 4), is tried again, which accelerates along a ridge that no single
  axis or diagonal follows.

The branch and bound takes the result through the witness search's interval checks (certain
feasibility and the outward-rounded value on ``[p, p]``), as for any candidate.
"""

from __future__ import annotations

import itertools

import numpy as np

__all__ = ["compass_search", "directions"]

_MIN_MARGIN = 1e-9  # float margin kept by a move (interval-certain feasibility needs a few ulps)
_TARGET = 1e-6      # a restoration aims at this margin of each violated conjunct
_ROUNDS = 3         # ... in at most this many Newton rounds
_REL_H = 1e-7       # forward-difference step of the conjuncts' gradients, relative to max(1, |z|)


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


def _gradients(relations, Z, free):
    """Forward-difference gradients ``(m, K, d)`` of the conjuncts at ``Z`` (one call)."""
    m, d = Z.shape
    f = free.size
    H = _REL_H * np.maximum(1.0, np.abs(Z))
    P = np.repeat(Z[:, None, :], 1 + f, axis=1)
    P[:, 1 + np.arange(f), free] += H[:, free]
    V = relations(P.reshape(-1, d)).reshape(m, 1 + f, -1)
    G = np.zeros((m, V.shape[2], d))
    G[:, :, free] = ((V[:, 1:, :] - V[:, :1, :]) / H[:, free, None]).transpose(0, 2, 1)
    return np.where(np.isfinite(G), G, 0.0)


def _restore(relations, P, G, k, lo, hi):
    """Move the rows of ``P`` that violate a conjunct back along its gradient at their start
    (rows ``k s .. k s + k - 1`` of ``P`` are the trial points of start ``s``, ``G[s]`` its
    gradients). Returns the moved points and the conjuncts' values there."""
    N = np.repeat(G, k, axis=0)  # (rows, K, d): whole arrays, fewer numpy calls than subsets
    nn = np.einsum("ikj,ikj->ik", N, N)
    inv = np.where(nn > 0, 1.0 / np.where(nn > 0, nn, 1.0), 0.0)
    for r in range(_ROUNDS + 1):
        E = relations(P)
        bad = ~(E >= _TARGET)
        if r == _ROUNDS or not bad.any():
            break
        t = np.where(bad & np.isfinite(E), (_TARGET - E) * inv, 0.0)
        P = np.clip(P + np.einsum("ik,ikj->ij", t, N), lo, hi)
    return P, E


def compass_search(value, margin, lo, hi, starts, step, *, iters: int = 48,
                   min_step: float = 1e-7, relations=None, pattern=()) -> np.ndarray:
    """Improve ``starts`` (shape ``(m, d)``) by compass steps; returns the final points.

    Parameters
    ----------
    value : callable
        ``value(P) -> (n,)`` float objective to maximise (NaN: not a candidate).
    margin : callable or None
        ``margin(P) -> (n,)`` float margin of the constraint (``> 0`` where it holds); None
        when ``relations`` are the whole constraint (their minimum is then the margin).
    lo, hi : numpy.ndarray
        The root box (points are clipped to it).
    starts, step : numpy.ndarray
        Start points and initial step per start and dimension (same shape).
    iters : int, keyword-only
        Steps at most.
    min_step : float, keyword-only
        A start stops when its largest step falls below ``min_step`` times the root box width.
    relations : callable, optional
        ``relations(P) -> (n, K)``: the region's conjuncts ``e_k`` (``>= 0`` where they hold);
        trial points that violate one are restored onto the boundary (module docstring).
    pattern : sequence of float, keyword-only
        Scalings of the last successful displacement tried as pattern moves (empty: none).
    """
    X = np.array(starts, dtype=np.float64, copy=True)
    S = np.array(step, dtype=np.float64, copy=True)
    S0 = S.copy()
    m, d = X.shape
    if m == 0:
        return X
    D = directions(d)
    pat = np.asarray(pattern, dtype=np.float64).reshape(-1)
    k = D.shape[0] + pat.size
    last = np.zeros((m, d))
    free = np.flatnonzero(hi > lo)
    with np.errstate(all="ignore"):
        fx = np.where(np.isnan(v := value(X)), -np.inf, v)
        floor = min_step * float(np.max(hi - lo))
        for _ in range(iters):
            live = S.max(axis=1) > floor
            if not live.any():
                break
            idx = np.flatnonzero(live)
            moves = D[None] * S[idx, None, :]
            if pat.size:
                moves = np.concatenate([moves, pat[None, :, None] * last[idx, None, :]], axis=1)
            P = np.clip(X[idx, None, :] + moves, lo, hi).reshape(-1, d)
            E = None
            if relations is not None and free.size:
                P, E = _restore(relations, P, _gradients(relations, X[idx], free), k, lo, hi)
            v = value(P)
            ok = np.isfinite(v) & (v > np.repeat(fx[idx], k))  # the margin only where it helps
            if margin is None and E is not None:  # the conjuncts are the whole constraint
                with np.errstate(invalid="ignore"):
                    ok &= E.min(axis=1) > _MIN_MARGIN
            else:
                at = np.flatnonzero(ok)
                if at.size:
                    ok[at] = margin(P[at]) > _MIN_MARGIN
            v = np.where(ok, v, -np.inf).reshape(idx.size, k)
            j = np.argmax(v, axis=1)
            best = v[np.arange(idx.size), j]
            up = best > fx[idx]
            moved = idx[up]
            new = P.reshape(idx.size, k, d)[np.flatnonzero(up), j[up]]
            last[moved] = new - X[moved]
            last[idx[~up]] = 0.0
            X[moved] = new
            fx[moved] = best[up]
            S[idx[~up]] *= 0.5
            if pat.size:  # with pattern moves a success also doubles the step (at most the first)
                S[moved] = np.minimum(2.0 * S[moved], S0[moved])
    return X
