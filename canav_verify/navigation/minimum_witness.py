"""Critical points of psi found numerically, and the proved failure witness of NF.

:func:`critical_points` runs a seeded multi-start search (descent on psi for minima, damped
Newton on ``grad psi`` for every critical point) at a few target positions: floats, reported
with their Morse index, never a sound side. :func:`prove_minimum` turns a numerical local
minimum with ``J >= delta`` into a proof: Krawczyk's test on ``F = kappa J grad psi`` shows a
unique zero in a small box ``Q`` (x fixed at a float point of the target disc), the scaled
curvature ``kappa J^2 hess psi`` is positive definite on ``Q`` (congruence and Gershgorin) and
``Q`` lies certainly in the region. Then psi(., x), hence phi(., x), has a strict local minimum
with ``J >= delta``: NF fails.
"""

from __future__ import annotations

import base64
from dataclasses import dataclass

import numpy as np

from canav_verify.intervals.arith import Interval
from canav_verify.navigation import compose
from canav_verify.navigation.krawczyk import congruent_gershgorin, krawczyk_contains

__all__ = ["CriticalPoint", "MinimumWitness", "critical_points", "interval_pieces", "lower_end",
           "prove_minimum", "scalar_interval", "target_samples", "upper_end"]


@dataclass(frozen=True)
class CriticalPoint:
    """A numerical critical point of psi(., x) (model frame).

    Attributes
    ----------
    q, x : tuple of float
    J : float
    index : int
        Morse index (number of negative eigenvalues of hess psi).
    grad_norm : float
        ``||grad psi||`` at the point (1/m).
    """

    q: tuple
    x: tuple
    J: float
    index: int
    grad_norm: float


@dataclass(frozen=True)
class MinimumWitness:
    """A proved strict local minimum of psi(., x) with ``J >= delta`` (model frame).

    Attributes
    ----------
    x : tuple of float
    q_lo, q_hi : tuple of float
        The Krawczyk box.
    y : tuple of float
        The point Krawczyk's operator is centred at (the numerical minimum).
    Y : ndarray (2N, 2N)
        Approximate inverse Jacobian used by the test.
    P : ndarray (2N, 2N)
        Congruence used by the definiteness test.
    J : float
        J at ``y`` (float).
    """

    x: tuple
    q_lo: tuple
    q_hi: tuple
    y: tuple
    Y: np.ndarray
    P: np.ndarray
    J: float

    def to_dict(self) -> dict:
        """JSON form (exact floats as hex; matrices as base64 of little-endian float64)."""
        def b64(a):
            return base64.b64encode(np.ascontiguousarray(a, dtype="<f8").tobytes()).decode()
        return {"x": [float(v).hex() for v in self.x],
                "q_lo": [float(v).hex() for v in self.q_lo],
                "q_hi": [float(v).hex() for v in self.q_hi],
                "y": [float(v).hex() for v in self.y],
                "Y": b64(self.Y), "P": b64(self.P), "J": self.J}


def _points(ev, Q, X, kappa):
    """Float psi, grad psi, hess psi, J and inside-F' at points (Q (n, 2N), X (n, 2))."""
    L = ev.layout
    n = Q.shape[0]
    V = ev.pieces_at(np.column_stack([Q, X]))
    sel, inv = ev.point_selectors(np.zeros(n, dtype=np.int64))
    with np.errstate(all="ignore"):
        F = np.stack(compose.field(L, V, kappa, sel, inv), axis=1)
        Cd = compose.curvature(L, V, kappa, sel, inv)
        d = L.n
        C = np.empty((n, d, d))
        for (a, b), v in Cd.items():
            C[:, a, b] = C[:, b, a] = v
        J = V[L.J]
        B = np.stack([V[i] for i in L.beta], axis=1)
        inside = np.all(B > 0, axis=1) & (J > 0) & np.all(np.isfinite(F), axis=1)
        psi = np.where(inside, np.log(np.where(inside, J, 1.0))
                       - np.log(np.where(B > 0, B, 1.0)).sum(axis=1) / kappa, np.inf)
        g = F / (kappa * J[:, None])
        H = C / (kappa * J[:, None, None] ** 2)
    return psi, g, H, J, inside


def target_samples(region, k: int = 5) -> np.ndarray:
    """The disc centre and ``k - 1`` points at 0.9 of its radius (model frame)."""
    c = np.asarray(region.disc_center, dtype=float)
    r = 0.9 * region.disc_radius
    ang = 2 * np.pi * np.arange(k - 1) / max(k - 1, 1)
    return np.vstack([c[None, :], c + r * np.column_stack([np.cos(ang), np.sin(ang)])])


def _starts(region, n, rng) -> np.ndarray:
    lo, hi = region.root
    d = region.model.dim
    return rng.uniform(lo[:d], hi[:d], size=(n, d))


def _descend(ev, Q, X, kappa, iters=400):
    psi, g, _, _, inside = _points(ev, Q, X, kappa)
    Q = Q[inside]
    X = X[inside]
    psi, g = psi[inside], g[inside]
    step = np.full(Q.shape[0], 1.0)
    for _ in range(iters):
        with np.errstate(all="ignore"):
            dirn = g / np.linalg.norm(g, axis=1, keepdims=True)
        trial = Q - step[:, None] * np.nan_to_num(dirn)
        p2, g2, _, _, in2 = _points(ev, trial, X, kappa)
        better = in2 & (p2 < psi)
        Q[better], psi[better], g[better] = trial[better], p2[better], g2[better]
        step = np.where(better, step * 1.5, step * 0.35)
        if np.all(step < 1e-9):
            break
    return Q, X


def _newton(ev, Q, X, kappa, iters=60, max_step=1.0):
    for _ in range(iters):
        _, g, H, _, inside = _points(ev, Q, X, kappa)
        ok = inside & np.all(np.isfinite(H), axis=(1, 2))
        dq = np.zeros_like(Q)
        if ok.any():
            try:
                dq[ok] = np.linalg.solve(H[ok], g[ok][..., None])[..., 0]
            except np.linalg.LinAlgError:
                dq[ok] = np.linalg.lstsq(H[ok][0], g[ok][0], rcond=None)[0]
        n = np.linalg.norm(dq, axis=1, keepdims=True)
        dq = np.where(n > max_step, dq * max_step / np.maximum(n, 1e-300), dq)
        trial = Q - dq
        _, _, _, _, in2 = _points(ev, trial, X, kappa)
        Q = np.where((ok & in2)[:, None], trial, Q)
    return Q


def critical_points(ev, kappa: float, *, starts: int = 64, seed: int = 0,
                    targets=None, tol: float = 1e-7) -> tuple:
    """Critical points of psi(., x) with ``J >= delta`` found numerically (floats).

    Parameters
    ----------
    ev : ClaimEvaluators
    kappa : float
    starts : int
        Starts per target position (half descend, all polish with Newton).
    seed : int
    targets : ndarray (k, 2), optional
        Target positions (model frame); default :func:`target_samples`.
    tol : float
        ``||grad psi|| * (1 + |q|)`` below which a point counts as critical.

    Returns
    -------
    tuple of CriticalPoint
    """
    region = ev.region
    rng = np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(14,)))
    targets = target_samples(region) if targets is None else np.atleast_2d(targets)
    found = []
    for x in targets:
        Q0 = _starts(region, starts, rng)
        X0 = np.broadcast_to(x, (starts, 2)).copy()
        Qd, Xd = _descend(ev, Q0.copy(), X0, kappa)
        Q = np.vstack([Qd, Q0])
        X = np.vstack([Xd, X0])
        Q = _newton(ev, Q, X, kappa)
        _, g, H, J, inside = _points(ev, Q, X, kappa)
        gn = np.linalg.norm(g, axis=1)
        good = inside & (J >= region.delta) & (gn * (1 + np.abs(Q).max(axis=1)) < tol)
        for r in np.flatnonzero(good):
            if any(np.allclose(Q[r], c.q, atol=1e-5) and np.allclose(X[r], c.x) for c in found):
                continue
            w = np.linalg.eigvalsh(H[r])
            found.append(CriticalPoint(tuple(map(float, Q[r])), tuple(map(float, X[r])),
                                       float(J[r]), int(np.sum(w < 0)), float(gn[r])))
    return tuple(found)


def interval_pieces(ev, qlo, qhi, x):
    """The model's pieces and region constraints enclosed on the box ``[qlo, qhi]`` at target ``x``."""
    lo = np.concatenate([qlo, x])[None, :]
    hi = np.concatenate([qhi, x])[None, :]
    return ev.pieces(lo, hi), ev.constraints(lo, hi)


def scalar_interval(a, b):
    """The engine's one-element interval ``[a, b]``."""
    return Interval(np.array([float(a)]), np.array([float(b)]))


def lower_end(v):
    """The lower end of a one-element interval, as a float."""
    return float(np.asarray(v.lo).reshape(-1)[0])


def upper_end(v):
    """The upper end of a one-element interval, as a float."""
    return float(np.asarray(v.hi).reshape(-1)[0])


def jacobian_and_curvature(L, V, kappa, sel, inv):
    """``dF/dq = (grad J F^T ... )``: ``jac[a][b] = (F_a dJ/dq_b + C_ab) / J`` and ``C``.

    With ``F = kappa J grad psi`` and ``C = kappa J^2 hess psi`` (mask 0).
    """
    F = compose.field(L, V, kappa, sel, inv)
    Cd = compose.curvature(L, V, kappa, sel, inv)
    n = L.n
    C = [[Cd[(min(a, b), max(a, b))] for b in range(n)] for a in range(n)]
    J = V[L.J]
    jac = [[(F[a] * V[L.gJ[b]] + C[a][b]) / J for b in range(n)] for a in range(n)]
    return jac, C


def sel0(k, b):
    """The selector of mask 0 (no shell scaled): every ``beta'_k`` enters as 1."""
    return 1.0


def inv0(k, b):
    """The reciprocal of mask 0: ``1 / beta'_k`` as it is."""
    return 1.0 / b


def krawczyk_centre(ev, kappa, q, x):
    """Krawczyk's centre data for ``kappa J grad psi`` at the point ``(q, x)`` (mask 0):
    ``(pieces, field, Y)``, the pieces' and the field's enclosures at the point and the
    preconditioner ``Y``, the inverse of the midpoint of the field's Jacobian; None when that
    Jacobian is not finite or singular."""
    L = ev.layout
    Vy, _ = interval_pieces(ev, q, q, x)
    Fy = compose.field(L, Vy, float(kappa), sel0, inv0)
    jy, _ = jacobian_and_curvature(L, Vy, float(kappa), sel0, inv0)
    Jm = np.array([[(lower_end(v) + upper_end(v)) / 2 for v in row] for row in jy])
    if not np.all(np.isfinite(Jm)):
        return None
    try:
        return Vy, Fy, np.linalg.inv(Jm)
    except np.linalg.LinAlgError:
        return None


def prove_minimum(ev, kappa: float, q, x) -> MinimumWitness | None:
    """Try to prove a strict local minimum of psi(., x) near the float point ``q``.

    Returns
    -------
    MinimumWitness or None
        None when no box of the tried sizes passes every test.
    """
    region = ev.region
    L = ev.layout
    q = np.asarray(q, dtype=float)
    x = np.asarray(x, dtype=float)
    P_ = region.n_pairs

    centre = krawczyk_centre(ev, kappa, q, x)
    if centre is None:
        return None
    Vy, Fy, Y = centre
    for rel in (1e-9, 1e-7, 1e-5, 1e-3):
        r = rel * (1.0 + np.abs(q).max())
        qlo, qhi = q - r, q + r
        V, (GLO, _) = interval_pieces(ev, qlo, qhi, x)
        if not (np.all(GLO[0, :P_] > 0) and np.all(GLO[0, P_:] >= 0)):
            continue
        jac, C = jacobian_and_curvature(L, V, float(kappa), sel0, inv0)
        if not krawczyk_contains(Fy, jac, Y, q, qlo, qhi, scalar_interval, lower_end, upper_end):
            continue
        mid = np.array([[(lower_end(v) + upper_end(v)) / 2 for v in row] for row in C])
        try:
            P = np.linalg.inv(np.linalg.cholesky(mid))
        except np.linalg.LinAlgError:
            return None
        if congruent_gershgorin(C, P, scalar_interval, lower_end):
            Jv = float((lower_end(Vy[L.J]) + upper_end(Vy[L.J])) / 2)
            return MinimumWitness(tuple(map(float, x)), tuple(map(float, qlo)),
                                  tuple(map(float, qhi)), tuple(map(float, q)), Y, P, Jv)
    return None
