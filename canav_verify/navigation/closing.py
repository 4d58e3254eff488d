"""Closing boxes of the NF branch and bound: one batch of boxes -> a claim per box or a split.

For each box, in order: (a) a constraint certainly false (outside), or (a') the box lies in the
NEAR box of the evaluators' ``near`` half-width (covered, :mod:`.relative`; relative evaluators
read boxes over ``(a, x)``, where the mean-value forms are not offered); (b) ``u . F > 0`` with
``F = kappa grad J - J grad log beta'`` and the shells of the mask bounded one-sidedly (see
:mod:`.record`), ``u`` the signs of the components of certain sign, the field at the centre,
the shells' inward normals or the enclosure's midpoint, then the mean-value form on interior
boxes; (b') the same along ``e_j = (q_j - x)/||q_j - x||`` on boxes within CONE_REACH widths of
J's cone point ``q_j = x``; (b'') HC4 over the region's constraints and the critical equations
empties the box (:mod:`.critical_hc4`, boxes without a cone point); (c'') ``E_j < 0``, equal at
critical points to the curvature along robot j's unit tangent about x (:mod:`.cone`), on boxes where robot j may be inside r_s; (c')
``W W psi < 0`` with ``W`` turning robot j about x with weight ``w_j`` (:mod:`.angular`; ``w`` the eigenvector of the smallest angular curvature at the centre,
then the rigid orbit ``w = 1``); (c) ``eta^T D_S (kappa J^2 hess psi) D_S eta < 0`` with ``eta``
the eigenvector of the smallest eigenvalue at the centre: the natural enclosure, then (mask 0) the
per-term form ``sup P - kappa inf (grad J . eta)^2`` and the centred form (:mod:`.centred`).
The mask S holds the pairs whose ``beta'_ij`` may be small on the box: ``inf beta'_ij <= TAU
sup beta'_ij``. Open boxes are bisected along the side of largest field smear, or the widest side
when that one is under SLIVER of it (:func:`smear_dims`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from canav_verify.intervals.arith import Interval
from canav_verify.navigation import centred, compose
from canav_verify.navigation.angular import angular_quad
from canav_verify.navigation.cone import cone_quad
from canav_verify.navigation.cone_tight import cone_tight
from canav_verify.navigation.evaluators import as_arrays, dot_lower, quad_upper
from canav_verify.navigation.record import (
    COVERED,
    NO_CRITICAL,
    NO_CRITICAL_HC4,
    OUTSIDE,
    RADIAL,
    SADDLE,
    SADDLE_ANGULAR,
    SADDLE_CENTRED,
    SADDLE_CONE,
    SADDLE_RADIAL,
    record_vectors,
    split_point,
)
from canav_verify.navigation.relative import args_clear, covered, is_relative, robot_offsets

__all__ = ["BatchClaims", "close_batch", "smear_dims"]

TAU = 0.25
MV_WIDTH = 1.0  # the mean-value form is tried on boxes at most this wide (m)
# the centred form of claim (c) is tried on boxes at most this wide: off (0) by default, since on
# paper-fig3 it closed none of the boxes the per-term form left open (3.2 M boxes) and cost 30%
# of the throughput; the record and the re-check keep it (claim saddle_centred)
CENTRED_WIDTH = 0.0
CONE_REACH = 8.0  # the radial claims are tried on boxes this many widths from a cone point
OPEN = 255
# try claim saddle_angular (:mod:`.angular`) before claim (c): True, False, or None (auto: only
# where some robot has no cone-point plan, e.g. N >= 3). Round 7: with the HC4 and cone claims it is
# redundant where every robot has a plan: paper-fig3 in 150 s reached the same undecided volume
# per box without it (3.2e-5 at 3.0 M boxes) at about 20 us a box less; the certified team
# 186,931 boxes without it, 185,939 with it (7.0 s against 8.8 s); paper-fig2 2,661 / 2,623
ANGULAR = None
CONE = True  # try claim saddle_cone (:mod:`.cone`) after the radial claims
CONE_TIGHT = True  # and, where cone_quad fails, its joint bound (:mod:`.cone_tight`)
# try claim no_critical_hc4 (:mod:`.critical_hc4`) after the radial claims: on 2,000 open boxes of
# a 120 s paper-fig3 run it emptied 1,651, at about 25 us a box
HC4 = True
# smallest side ratio that smear_dims still bisects: 1/2 (cone6; 1/64 before). On paper-fig3 the
# field smear at the centre left one robot's side 16x wider than the others where that robot sits
# on its sensing ring (hess J ~ 2 e e^T there), and the pair term's enclosure over that side then
# swamped every claim: 20 such boxes of the 200 s frontier took 365,754 boxes to close at 1/64,
# 51,218 at 1/2; 1,500 sampled ones 681,884 -> 239,692
SLIVER = 0.5


@dataclass(frozen=True)
class BatchClaims:
    """Per box: ``code`` (a claim or OPEN), ``constraint``, ``vector``, ``mask``, ``radial``."""

    code: np.ndarray
    constraint: np.ndarray
    vector: np.ndarray
    mask: np.ndarray
    radial: np.ndarray


def _masks(LO, HI, P) -> np.ndarray:
    small = LO[:, :P] <= TAU * HI[:, :P]
    bits = (1 << np.arange(P, dtype=np.int64))[None, :]
    return (small * bits).sum(axis=1)


def _shells_ok(L, V, U, m, P) -> np.ndarray:
    """``u . grad beta'_k < 0`` certainly (or identically 0) for every shell k in the mask."""
    ok = np.ones(U.shape[0], dtype=bool)
    for kk in range(P):
        on = (m >> kk & 1).astype(bool)
        if not on.any():
            continue
        d = Interval(np.zeros(U.shape[0]), np.zeros(U.shape[0]))
        zero = np.ones(U.shape[0], dtype=bool)
        for c in range(U.shape[1]):
            if (kk, c) in L.gb:
                d = d + V[L.gb[(kk, c)]] * U[:, c]
                zero &= U[:, c] == 0
        dh = np.asarray(d.hi)
        ok &= ~on | zero | (dh < 0)
    return ok


def _normalise(V) -> tuple[np.ndarray, np.ndarray]:
    n = np.linalg.norm(V, axis=1)
    good = np.isfinite(n) & (n > 0)
    U = np.zeros_like(V)
    U[good] = V[good] / n[good, None]
    return record_vectors(U), good  # frontier6: claims are proved with the recorded vector


def smear_dims(ev, lo, hi, kappa) -> np.ndarray:
    """The side to bisect per box: the largest smear ``w_g ||dF/dz_g (c)||_1`` of the field
    ``F = kappa grad J - J grad log beta'`` at the centre (floats: only a choice, recorded in
    the tree), the widest side where the Jacobian is not finite."""
    L = ev.layout
    n, q = lo.shape[0], ev.psi.dim
    C = split_point(lo, hi)
    V = ev.pieces_at(C)
    sel, inv = ev.point_selectors(np.zeros(n, dtype=np.int64))
    with np.errstate(all="ignore"):
        F = compose.field(L, V, kappa, sel, inv)
        Cd = compose.curvature(L, V, kappa, sel, inv)
        J = V[L.J]
        gl = []
        for a in range(q):
            s = 0.0
            for kk in range(len(L.pairs)):
                if (kk, a) in L.gb:
                    s = s + V[L.gb[(kk, a)]] / V[L.beta[kk]]
            gl.append(s)
        S = np.zeros((n, q + 2))
        rel = is_relative(ev)  # boxes over (a, x): d/dx at fixed a adds the robots' d/dq
        for a in range(q):
            dq = [(F[a] * V[L.gJ[b]] + Cd[(min(a, b), max(a, b))]) / J for b in range(q)]
            for b in range(q):
                S[:, b] += np.abs(dq[b])
            for m in range(2):
                d = kappa * V[L.dgx[(a, m)]] if (a, m) in L.dgx else 0.0
                S[:, q + m] += np.abs(d - V[L.gxJ[m]] * gl[a]
                                      + (sum(dq[m::2]) if rel else 0.0))
        S *= hi - lo
    bad = ~np.all(np.isfinite(S), axis=1)
    S[bad] = (hi - lo)[bad]
    j = np.argmax(S, axis=1)
    # a side narrower than SLIVER x the widest one is not split again (near beta' = 0 the smear
    # of one side blows up and would bisect it down to zero width): split the widest side
    w = hi - lo
    sliver = w[np.arange(n), j] < SLIVER * w.max(axis=1)
    j[sliver] = np.argmax(w[sliver], axis=1)
    return j


def _const(a) -> Interval:
    a = np.asarray(a, dtype=float)
    return Interval(a, a)


def _radial_saddle(ev, idx, r, V, blo, bhi, kappa, E, code, vector) -> np.ndarray:
    """Claim (c) as ``sup P - kappa inf S^2 < 0`` (:func:`.centred.saddle_radial`) on the
    batch rows ``r`` (mask 0); returns the mask of the rows it did not close."""
    if r.size == 0:
        return np.zeros(0, dtype=bool)
    q = ev.psi.dim
    sub = [Interval(np.asarray(v.lo)[r], np.asarray(v.hi)[r]) for v in V]
    v3 = ev.pieces3(blo[r], bhi[r])
    with np.errstate(all="ignore"):
        P, S = centred.saddle_radial(ev.layout, ev.third, sub, v3, kappa,
                                     [E[r, a] for a in range(q)], _const)
        SS = S * S  # [lo^2, hi^2] rounded outward when S has one sign
        lb = np.maximum(np.asarray(SS.lo), 0.0)
        up = np.asarray((P - Interval(lb, lb) * kappa).hi)
    ok = np.where(np.isnan(up), False, up < 0)
    code[idx[r[ok]]] = SADDLE_RADIAL
    vector[idx[r[ok]]] = E[r[ok]]
    return ~ok


def _centred_saddle(ev, idx, r, V, blo, bhi, C, kappa, E, code, vector) -> None:
    """Claim (c) in centred form (:mod:`.centred`) on the batch rows ``r`` (mask 0)."""
    if r.size == 0:
        return
    q = ev.psi.dim
    sub = [Interval(np.asarray(v.lo)[r], np.asarray(v.hi)[r]) for v in V]
    v3 = ev.pieces3(blo[r], bhi[r])
    vc = ev.pieces(C[r], C[r])
    dz = [Interval(blo[r, k], bhi[r, k]) - C[r, k] for k in range(q + 2)]
    eta = [E[r, a] for a in range(q)]
    with np.errstate(all="ignore"):
        up = np.asarray(centred.saddle_mean_value(ev.layout, ev.third, sub, v3, vc, kappa, eta,
                                                  dz, _const).hi)
    ok = np.where(np.isnan(up), False, up < 0)
    code[idx[r[ok]]] = SADDLE_CENTRED
    vector[idx[r[ok]]] = E[r[ok]]


def _sup_quad(P, S) -> np.ndarray:
    """Sound ``sup (P - S^2)`` per row, ``inf S^2 = 0`` where S's enclosure holds 0 (NaN: inf)."""
    SS = S * S  # [lo^2, hi^2] rounded outward when S has one sign
    lb = np.maximum(np.asarray(SS.lo), 0.0)
    up = np.asarray((P - Interval(lb, lb)).hi)
    return np.where(np.isnan(up), np.inf, up)


def angular_weights(ev, C, kappa) -> np.ndarray:
    """Per centre, the eigenvector of the smallest eigenvalue of ``Theta_ab = V_a V_b psi`` (the
    angular Hessian, :mod:`.angular`), rows of zeros where it is not finite (floats: a guide)."""
    T, N = ev.angular, ev.region.n_robots
    v = ev.angular_pieces_at(C)
    n = C.shape[0]
    with np.errstate(all="ignore"):
        def q(w):
            P, S = angular_quad(T, v, kappa, [np.full(n, float(a)) for a in w], lambda a: a)
            return P - S * S
        Th = np.empty((n, N, N))
        eye = np.eye(N)
        for a in range(N):
            Th[:, a, a] = q(eye[a])
        for a in range(N):
            for b in range(a + 1, N):
                Th[:, a, b] = Th[:, b, a] = (q(eye[a] + eye[b]) - Th[:, a, a] - Th[:, b, b]) / 2
    W = np.zeros((n, N))
    fin = np.all(np.isfinite(Th), axis=(1, 2))
    if fin.any():
        W[fin] = record_vectors(np.linalg.eigh(Th[fin])[1][:, :, 0])
    return W


def _angular_saddle(ev, idx, r, blo, bhi, C, kappa, code, vector, mask) -> None:
    """Claim saddle_angular (:mod:`.angular`) on the batch rows ``r``: the weights of the
    smallest angular curvature at the centre, then the rigid orbit ``w = 1``."""
    if r.size == 0 or ev.angular is None:
        return
    N = ev.region.n_robots
    v = ev.angular_pieces(blo[r], bhi[r])
    cands = (angular_weights(ev, C[r], kappa), np.ones((r.size, N)))
    todo = np.ones(r.size, dtype=bool)
    for W in cands:
        t = np.flatnonzero(todo & np.any(W != 0, axis=1))
        if t.size == 0:
            continue
        sub = [Interval(np.asarray(x.lo)[t], np.asarray(x.hi)[t]) for x in v]
        with np.errstate(all="ignore"):
            P, S = angular_quad(ev.angular, sub, kappa, [W[t, j] for j in range(N)], _const)
            ok = _sup_quad(P, S) < 0
        rows = r[t[ok]]
        code[idx[rows]] = SADDLE_ANGULAR
        vector[idx[rows], :N] = W[t[ok]]
        vector[idx[rows], N:] = 0.0
        mask[idx[rows]] = 0  # the claim scales no shell (its record's mask is 0)
        todo[t[ok]] = False


def _top(v) -> Interval:
    hi = np.asarray(v.hi, dtype=float)
    return Interval(hi, hi)


def _cone_saddle(ev, idx, r, blo, bhi, kappa, code, vector, mask) -> None:
    """Claim saddle_cone (:mod:`.cone`) on the batch rows ``r``: per robot j with a plan, on the
    boxes whose ``sup ||q_j - x||`` (floats: a filter) is below ``-c1/c0`` (where j's sensing
    cone curves down along its tangent)."""
    T = ev.cone
    if r.size == 0 or T is None:
        return
    todo = np.ones(r.size, dtype=bool)
    v = None
    for j, plan in enumerate(T.plans):
        if plan is None:
            continue
        a_lo, a_hi = robot_offsets(ev, blo[r], bhi[r], j)
        far = np.maximum(np.abs(a_lo), np.abs(a_hi))
        t = np.flatnonzero(todo & (np.linalg.norm(far, axis=1) * plan.c0 < -plan.c1))
        if t.size == 0:
            continue
        if v is None:
            v = ev.cone_pieces(blo[r], bhi[r])
        sub = [Interval(np.asarray(x.lo)[t], np.asarray(x.hi)[t]) for x in v]
        with np.errstate(all="ignore"):
            up = np.asarray(cone_quad(T, j, sub, kappa, _const, _top).hi)
            ok = np.where(np.isnan(up), False, up < 0)
            if CONE_TIGHT and not ok.all():  # round 8: the joint bound (:mod:`.cone_tight`)
                tight = cone_tight(T, j, sub, kappa, ev.region.delta, ev.cone_arith)
                ok |= tight is not None and np.where(np.isnan(tight), False, tight < 0)
        for b, *_ in plan.shells:  # sup beta'_k > 0: the bound -h/sup beta'_k is finite
            ok &= np.asarray(sub[b].hi) > 0
        rows = r[t[ok]]
        code[idx[rows]] = SADDLE_CONE
        vector[idx[rows]] = 0.0
        vector[idx[rows], j] = 1.0
        mask[idx[rows]] = 0  # the claim scales no shell (its record's mask is 0)
        todo[t[ok]] = False


def close_batch(ev, lo, hi, kappa, *, saddle_width: float) -> BatchClaims:
    """Try every claim on the boxes ``[lo, hi]`` (arrays (n, 2N+2)).

    Parameters
    ----------
    ev : ClaimEvaluators
    lo, hi : ndarray
    kappa : float
        An exact double (the certified gain).
    saddle_width : float
        Claim (c) is tried only on boxes whose widest side is at most this (it costs more).
    """
    n, q = lo.shape[0], ev.psi.dim
    P = ev.region.n_pairs
    L = ev.layout
    code = np.full(n, OPEN, dtype=np.uint8)
    constraint = np.zeros(n, dtype=np.uint8)
    vector = np.zeros((n, q))
    radial = np.zeros(n, dtype=np.int8)
    GLO, GHI = ev.constraints(lo, hi)
    false = np.concatenate([GHI[:, :P] <= 0, GHI[:, P:] < 0], axis=1)
    out = false.any(axis=1)
    code[out] = OUTSIDE
    constraint[out] = np.argmax(false[out], axis=1)
    near = float(getattr(ev, "near", 0.0))  # FAR's boxes inside NEAR (:mod:`.relative`)
    if near > 0:
        cov = ~out & covered(lo, hi, q, near)
        code[cov] = COVERED
        out = out | cov
    mask = _masks(GLO, GHI, P)
    idx = np.flatnonzero(~out)
    if idx.size == 0:
        return BatchClaims(code, constraint, vector, mask, radial)
    blo, bhi, m = lo[idx], hi[idx], mask[idx]
    C = split_point(blo, bhi)
    V = ev.pieces(blo, bhi)
    sel1, inv1 = ev.onesided_selectors(m, GHI[idx, :P])
    FLO, FHI = as_arrays(compose.field(L, V, kappa, sel1, inv1))
    Vc = ev.pieces_at(C)
    psel, pinv = ev.point_selectors(np.zeros(idx.size, dtype=np.int64))
    with np.errstate(all="ignore"):
        Fc = np.stack(compose.field(L, Vc, kappa, psel, pinv), axis=1)
        toward = np.zeros_like(Fc)  # -sum of the unit normals of the shells in S
        for kk in range(P):
            on = (m >> kk & 1).astype(bool)
            g = np.zeros_like(Fc)
            for c in range(q):
                if (kk, c) in L.gb:
                    g[:, c] = Vc[L.gb[(kk, c)]]
            nrm = np.linalg.norm(g, axis=1, keepdims=True)
            toward -= np.where(on[:, None] & (nrm > 0), g / np.where(nrm > 0, nrm, 1.0), 0.0)
    # candidates for u: the signs of the components with a certain sign (then u . F >= the
    # sum of their distances from 0), the field at the centre, the shells' inward normals, the
    # enclosure's midpoint
    U = np.where(FLO > 0, 1.0, np.where(FHI < 0, -1.0, 0.0))
    ok = np.any(U != 0, axis=1) & (dot_lower(FLO, FHI, U) > 0) & _shells_ok(L, V, U, m, P)
    with np.errstate(invalid="ignore"):
        mid = np.where(np.isfinite(FLO) & np.isfinite(FHI), FLO / 2 + FHI / 2, 0.0)
    for cand in (Fc, toward, mid):
        U1, good = _normalise(cand)
        todo = ~ok & good
        if not todo.any():
            continue
        t = np.flatnonzero(todo)
        sub = [Interval(np.asarray(v.lo)[t], np.asarray(v.hi)[t]) for v in V]
        ok1 = (dot_lower(FLO[t], FHI[t], U1[t]) > 0) & _shells_ok(L, sub, U1[t], m[t], P)
        U[t[ok1]] = U1[t[ok1]]
        ok[t[ok1]] = True
    code[idx[ok]] = NO_CRITICAL
    vector[idx[ok]] = U[ok]
    if HC4:  # before the mean-value form: on paper-fig3's frontier it closes all that form does
        r = np.flatnonzero(code[idx] == OPEN)
        r = r[args_clear(ev, blo[r], bhi[r])]
        if r.size:
            code[idx[r[ev.critical_empty(blo[r], bhi[r], kappa)]]] = NO_CRITICAL_HC4
    # the mean-value form on interior boxes (mask 0), with u the field at the centre
    U1, good = _normalise(Fc)
    mv_width = -1.0 if is_relative(ev) else MV_WIDTH  # d/dx at fixed q: not over (a, x)
    t = np.flatnonzero((code[idx] == OPEN) & good & (m == 0)
                       & ((bhi - blo).max(axis=1) <= mv_width))
    if t.size:
        sub = [Interval(np.asarray(v.lo)[t], np.asarray(v.hi)[t]) for v in V]
        vc = ev.pieces(C[t], C[t])
        dz = [Interval(blo[t, k], bhi[t, k]) - C[t, k] for k in range(q + 2)]
        mv = compose.mean_value_dot(L, sub, vc, kappa, U1[t].T, dz)
        lo_mv = np.asarray(mv.lo)
        okm = np.where(np.isnan(lo_mv), False, lo_mv > 0)
        code[idx[t[okm]]] = NO_CRITICAL
        vector[idx[t[okm]]] = U1[t[okm]]
    for j in range(ev.region.n_robots):
        a_lo, a_hi = robot_offsets(ev, blo, bhi, j)
        # near J's cone point: the a-box is within CONE_REACH times its width of a = 0 (where
        # e_j turns too much over the box for a fixed u)
        gap = np.maximum(np.maximum(a_lo, -a_hi), 0.0)
        cone = np.all(gap <= CONE_REACH * (a_hi - a_lo), axis=1) & (code[idx] == OPEN)
        if not cone.any():
            continue
        Rv = compose.radial(L, V, kappa, sel1, inv1, j)
        RL, RH = np.asarray(Rv.lo), np.asarray(Rv.hi)
        for sgn in (1, -1):
            dots = compose.radial_shell_dots(L, V, j)
            good = cone & ((RL > 0) if sgn > 0 else (RH < 0))
            for kk, d in dots.items():
                on = (m >> kk & 1).astype(bool)
                dh = np.asarray((d * float(sgn)).hi)
                good &= ~on | (dh < 0)
            code[idx[good]] = RADIAL
            radial[idx[good]] = sgn * (j + 1)
            cone &= ~good
    width = (bhi - blo).max(axis=1)
    if CONE:
        _cone_saddle(ev, idx, np.flatnonzero(code[idx] == OPEN), blo, bhi, kappa, code, vector,
                     mask)
    angular = ANGULAR if ANGULAR is not None else (
        ev.cone is None or any(p is None for p in ev.cone.plans))
    if angular:
        _angular_saddle(ev, idx, np.flatnonzero((code[idx] == OPEN) & (width <= saddle_width)),
                        blo, bhi, C, kappa, code, vector, mask)
    try_c = (code[idx] == OPEN) & (width <= saddle_width)
    if try_c.any():
        with np.errstate(all="ignore"):
            Mc = compose.curvature(L, Vc, kappa, psel, pinv)
        M = np.empty((idx.size, q, q))
        for a, b in ev.upper:
            M[:, a, b] = M[:, b, a] = Mc[(a, b)]
        fin = try_c & np.all(np.isfinite(M), axis=(1, 2))
        E = np.zeros((idx.size, q))
        neg = np.zeros(idx.size, dtype=bool)
        if fin.any():
            w, vecs = np.linalg.eigh(M[fin])
            E[fin] = record_vectors(vecs[:, :, 0])
            neg[fin] = w[:, 0] < 0
        if neg.any():
            r = np.flatnonzero(neg)
            sub = [Interval(np.asarray(v.lo)[r], np.asarray(v.hi)[r]) for v in V]
            s2, i2 = ev.selectors(m[r])
            Cv = compose.curvature(L, sub, kappa, s2, i2)
            CLO, CHI = as_arrays([Cv[k] for k in ev.upper])
            okc = quad_upper(CLO, CHI, E[r], ev.upper) < 0
            code[idx[r[okc]]] = SADDLE
            vector[idx[r[okc]]] = E[r[okc]]
            if ev.third is not None:
                rest = r[~okc & (m[r] == 0)]
                rest = rest[_radial_saddle(ev, idx, rest, V, blo, bhi, kappa, E, code, vector)]
                cw = -1.0 if is_relative(ev) else CENTRED_WIDTH  # d/dx at fixed q
                _centred_saddle(ev, idx, rest[width[rest] <= cw], V, blo, bhi, C,
                                kappa, E, code, vector)
    return BatchClaims(code, constraint, vector, mask, radial)
