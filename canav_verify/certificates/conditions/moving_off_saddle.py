"""The moving-target condition on F3 minus the navigation record's saddle boxes (issue 18, item 2).

On a leaf of the navigation record closed by a no-critical-point claim (``NO_CRITICAL``,
``RADIAL``, ``NO_CRITICAL_HC4``) the field ``F = kappa grad_q J - J grad_q log beta'`` does not vanish, so there::

    R = J (grad_x J)^T Phi x / ||grad_q J - (J/kappa) grad log beta'||^2 = kappa^2 J N / ||F||^2

with ``N = (grad_x J)^T Phi x``, and for any vector ``u != 0``, ``||F|| >= (u . F) / ||u||``.
Hence, on a box ``B`` with ``(u . F)_lo > 0``::

    sup_{B and F3} R <= kappa^2 sup_B (J N)_+ ||u||^2 / (u . F)_lo^2

(``<= 0`` where ``J N <= 0`` on the box). The enclosures are taken on ``B`` and F3: every
``beta'_k`` is intersected with ``[epsilon, inf)`` and, for one robot, ``J`` with ``[delta,
inf)`` (their values at the points of F3 lie there), so a leaf that misses F3 is dropped
(``MISS``). ``u`` is the field's direction at the box's centre, the signs of its certain
components or the record's own ``u``; or ``||F|| >= |e_j . F|`` with ``e_j = (q_j - x)/||q_j -
x||`` (near J's cone point, where F turns too fast for one ``u``); or ``||F|| >= kappa
||grad J|| - J ||grad log beta'||`` with the proved ``inf_grad_J``: whichever gives the largest
lower bound. A box whose bound is above the
target is bisected (the navigation record's split rule, one local tree per leaf) until every
bound meets it or the budget runs out. The sound side of ``sup R`` over F3 minus the saddle and
undecided leaves is the largest box bound; the witness side is ``R`` at the best sampled point
of those leaves in F3 (floats, then 60 digits). Each law's ``log10 mu_min`` follows as on all of
F3 (``inf c`` over F3 bounds ``inf c`` over the subset).

A split navigation record (:mod:`canav_verify.navigation.relative`: a FAR tree over ``(q, x)``
whose ``covered`` leaves lie in a NEAR tree over ``(a, x)``, ``a_j = q_j - x``) has its
no-critical-point leaves in both trees: NEAR's are bounded with the evaluators compiled at ``q = a
+ x``, and the mean-value form's derivative in x at fixed a is ``d/dx + sum_j d/dq_j``; the record
lists NEAR's part under ``"near"``.

Not computed for eq 51 (the communication-noise receiver): its J is not C1 (near-field kink,
shadow chords), so neither R nor the mean-value form is defined across a kink.

This is where the Lyapunov function psi decreases, F3 minus the listed boxes (and, for a team,
minus the points of F3 with ``J < delta``, which lie outside the navigation record's region), not
a convergence theorem: it does not make the deployment certified where the condition on all of
F3 fails. The checker re-derives every box's bound in directed rounding, then arb
(:mod:`canav_verify.checker.moving_off_saddle_replay`); it relies on the navigation record having
been re-proved (the leaves' claims and boxes come from it).
"""

from __future__ import annotations

import base64
import math
import time

import numpy as np

from canav_verify.intervals.arith import Interval, sqrt
from canav_verify.navigation import compose
from canav_verify.navigation.evaluators import ClaimEvaluators
from canav_verify.navigation.nf_region import navigation_region
from canav_verify.navigation.record import (
    NO_CRITICAL,
    NO_CRITICAL_HC4,
    RADIAL,
    SADDLES,
    NavigationTree,
    split_point,
)
from canav_verify.navigation.relative import is_relative
from canav_verify.navigation.relative_evaluators import RelativeEvaluators

__all__ = ["FORMAT", "KEY", "MISS", "RADIAL_BOX", "TRIANGLE", "VECTOR", "off_saddle"]

FORMAT = "canav-moving-off-saddle/1"
KEY = "moving_target_off_saddle"
"""The record's name in the certificate's ``proof`` section."""
MISS, VECTOR, RADIAL_BOX, TRIANGLE = 0, 1, 2, 3
"""Per box: misses F3; ``u . F`` with a recorded ``u``; ``sign e_j . F`` (a recorded signed
robot);
``||F|| >= kappa max(g, ||grad J||_mig) - sup J sup ||grad log beta'||`` (``g`` the proved
``inf_grad_J`` over F3)."""
BUDGET_S = 300.0
"""A safety cap only (issue 16: the box budget decides, not the clock): the bundled teams reach
MAX_BOXES in 4-8 s on the 2-core machine; a 20 s cap bound under load and made a regeneration
differ from the committed certificate."""
MAX_BOXES = 150_000
"""Boxes the refinement may add to the navigation record's leaves (round 7: the leaves closed by
``no_critical_hc4`` are larger and nearer the critical set than claim (b)'s, and paper-fig3's
sound side stayed +inf at 50,000 boxes in all; 150,000 added boxes make it finite in ~12 s)."""
GAP = 0.25
"""Refine until the sound side is within 25% of the witness side (0.1 in log10 mu)."""
SAMPLES = 4
"""Random points per box for the witness, besides its centre."""
BATCH = 8192
CORNERS = 512
"""The boxes of largest bound whose corners are sampled too."""


def _b64(a, dtype) -> str:
    return base64.b64encode(np.ascontiguousarray(a, dtype=dtype).tobytes()).decode("ascii")


def _enclose(v: float) -> Interval:
    """An interval one ulp around the double ``v`` (it contains the decimal the model uses)."""
    return Interval(np.nextafter(v, -np.inf), np.nextafter(v, np.inf))


def _clamp(iv, floor: float) -> Interval:
    lo = np.maximum(np.asarray(iv.lo, dtype=float), floor)
    return Interval(lo, np.maximum(lo, np.asarray(iv.hi, dtype=float)))


class _Bounds:
    """Per-box bounds of ``sup R`` over box and F3 (engine float intervals)."""

    def __init__(self, prepared, ev, kappa, *, j_floor, epsilon, grad_floor):
        self.ev, self.L, self.kappa = ev, ev.layout, float(kappa)
        self.j_floor, self.eps = float(j_floor), float(epsilon)
        self.g_floor = max(float(grad_floor), 0.0)
        ws = prepared.workspace
        self.Phi = [[float(v) for v in row] for row in ws.target.Phi]
        self.off = [float(v) for v in prepared.dynamics_offset]
        self.P, self.q = ev.region.n_pairs, ev.psi.dim
        self.relative = is_relative(ev)  # boxes over (a, x), a_j = q_j - x (a NEAR tree)

    def miss(self, lo, hi, V) -> np.ndarray:
        """The boxes that certainly miss F3 (a ``beta'_k < epsilon``, ``J < delta`` for one
        robot, or x outside the target disc)."""
        _, GHI = self.ev.constraints(lo, hi)
        out = GHI[:, self.P + 1] < 0
        for kk in range(self.P):
            out |= np.asarray(V[self.L.beta[kk]].hi) < self.eps
        if self.j_floor > 0:
            out |= np.asarray(V[self.L.J].hi) < self.j_floor
        return out

    def on_F3(self, V) -> list:
        V = list(V)
        V[self.L.J] = _clamp(V[self.L.J], self.j_floor)
        for kk in range(self.P):
            V[self.L.beta[kk]] = _clamp(V[self.L.beta[kk]], self.eps)
        return V

    def jn_upper(self, lo, hi, V) -> np.ndarray:
        """``sup (J N)`` over the box (``N = (grad_x J)^T Phi x``, x in the frame of eq 3)."""
        xt = [Interval(lo[:, self.q + k], hi[:, self.q + k]) + _enclose(self.off[k])
              for k in range(2)]
        px = [_enclose(self.Phi[r][0]) * xt[0] + _enclose(self.Phi[r][1]) * xt[1]
              for r in range(2)]
        N = V[self.L.gxJ[0]] * px[0] + V[self.L.gxJ[1]] * px[1]
        hi_ = np.asarray((V[self.L.J] * N).hi, dtype=float)
        return np.where(np.isnan(hi_), np.inf, hi_)

    def field(self, V) -> list:
        def sel(k, b):
            return 1.0

        def inv(k, b):
            return 1.0 / b

        return compose.field(self.L, V, self.kappa, sel, inv), (sel, inv)

    def triangle(self, V) -> np.ndarray:
        """``kappa max(g, ||grad J||_mig) - sup J sup ||grad log beta'||`` (lower side)."""
        L, q = self.L, self.q
        n = np.asarray(V[L.J].hi).size
        mig = Interval(np.zeros(n), np.zeros(n))
        gl2 = Interval(np.zeros(n), np.zeros(n))
        for c in range(q):
            g = V[L.gJ[c]]
            m = np.where(np.asarray(g.lo) > 0, g.lo, np.where(np.asarray(g.hi) < 0, -np.asarray(
                g.hi), 0.0))
            mig = mig + Interval(m, m) * m
            s = Interval(np.zeros(n), np.zeros(n))
            for kk in range(self.P):
                if (kk, c) in L.gb:
                    s = s + V[L.gb[(kk, c)]] / V[L.beta[kk]]
            a = np.maximum(np.abs(np.asarray(s.lo, dtype=float)), np.abs(np.asarray(s.hi,
                                                                                  dtype=float)))
            gl2 = gl2 + Interval(a, a) * a
        gn = np.maximum(np.asarray(sqrt(mig).lo, dtype=float), self.g_floor)
        Jhi = np.asarray(V[L.J].hi, dtype=float)
        d = Interval(gn, gn) * self.kappa - Interval(Jhi, Jhi) * sqrt(gl2)
        lo = np.asarray(d.lo, dtype=float)
        return np.where(np.isnan(lo), -np.inf, lo)

    def bound(self, jn, dot_lo, norm2) -> np.ndarray:
        """``kappa^2 (J N)_+ ||u||^2 / (u . F)_lo^2`` rounded up (``inf`` where ``(u . F)_lo
        <= 0``, ``0`` where ``J N <= 0``)."""
        k2 = Interval(self.kappa, self.kappa) * self.kappa
        d = Interval(np.where(dot_lo > 0, dot_lo, 1.0), np.where(dot_lo > 0, dot_lo, 1.0))
        b = np.asarray((k2 * Interval(np.maximum(jn, 0.0), np.maximum(jn, 0.0))
                        * Interval(norm2, norm2) / (d * d)).hi, dtype=float)
        b = np.where(dot_lo > 0, b, np.inf)
        return np.where(jn <= 0, 0.0, b)


def _dot_lower(F, U) -> np.ndarray:
    s = Interval(np.zeros(U.shape[0]), np.zeros(U.shape[0]))
    for c in range(U.shape[1]):
        s = s + F[c] * U[:, c]
    lo = np.asarray(s.lo, dtype=float)
    return np.where(np.isnan(lo), -np.inf, lo)


def _norm2_upper(U) -> np.ndarray:
    s = Interval(np.zeros(U.shape[0]), np.zeros(U.shape[0]))
    for c in range(U.shape[1]):
        s = s + Interval(U[:, c], U[:, c]) * U[:, c]
    return np.asarray(s.hi, dtype=float)


def _evaluate(B, lo, hi, urec):
    """``(kind, u, signed robot, bound)`` per box (arrays)."""
    n, q = lo.shape[0], B.q
    kind = np.full(n, VECTOR, dtype=np.int8)
    bound = np.full(n, np.inf)
    U = np.zeros((n, q), dtype=np.float32)
    V = B.ev.pieces(lo, hi)
    miss = B.miss(lo, hi, V)
    kind[miss] = MISS
    bound[miss] = -np.inf
    live = np.flatnonzero(~miss)
    if not live.size:
        return kind, U, np.zeros(n, dtype=np.int8), bound
    sub = [Interval(np.asarray(v.lo)[live], np.asarray(v.hi)[live]) for v in V]
    Vf = B.on_F3(sub)
    jn = B.jn_upper(lo[live], hi[live], Vf)
    (F, si) = B.field(Vf)
    FLO = np.stack([np.asarray(f.lo, dtype=float) for f in F], axis=1)
    FHI = np.stack([np.asarray(f.hi, dtype=float) for f in F], axis=1)
    C = split_point(lo[live], hi[live])
    Vc = B.ev.pieces_at(C)
    psel, pinv = B.ev.point_selectors(np.zeros(live.size, dtype=np.int64))
    with np.errstate(all="ignore"):
        Fc = np.stack(compose.field(B.L, Vc, B.kappa, psel, pinv), axis=1)
        nc = np.linalg.norm(Fc, axis=1, keepdims=True)
        cands = [np.where((nc > 0) & np.isfinite(nc), Fc / np.where(nc > 0, nc, 1.0), 0.0),
                 np.where(FLO > 0, 1.0, np.where(FHI < 0, -1.0, 0.0)),
                 urec[live]]
    best, bu = np.full(live.size, np.inf), np.zeros((live.size, q), dtype=np.float32)
    Vc_iv = B.ev.pieces(C, C)
    dz = [Interval(lo[live, k], hi[live, k]) - C[:, k] for k in range(q + 2)]
    for cand in cands:
        u = np.nan_to_num(cand).astype(np.float16).astype(np.float32)  # recorded as float16
        u64 = u.astype(np.float64)
        with np.errstate(all="ignore"):  # the mean-value form on the whole box (not clamped)
            mv = np.asarray(compose.mean_value_dot(B.L, sub, Vc_iv, B.kappa, u64.T, dz,
                                                    relative=B.relative).lo,
                            dtype=float)
        mv = np.where(np.isnan(mv), -np.inf, mv)
        b = B.bound(jn, np.maximum(_dot_lower(F, u64), mv), _norm2_upper(u64))
        better = b < best
        best[better], bu[better] = b[better], u[better]
    tri = B.bound(jn, B.triangle(Vf), np.ones(live.size))
    better = tri < best
    best[better] = tri[better]
    kind[live[better]] = TRIANGLE
    S = np.zeros(n, dtype=np.int8)
    for j in range(B.ev.region.n_robots):  # ||F|| >= |e_j . F| (e_j a unit vector)
        Rv = compose.radial(B.L, Vf, B.kappa, *si, j)
        rl, rh = np.asarray(Rv.lo, dtype=float), np.asarray(Rv.hi, dtype=float)
        sgn = np.where(rl > 0, 1, np.where(rh < 0, -1, 0))
        dl = np.where(sgn > 0, rl, np.where(sgn < 0, -rh, -np.inf))
        b = B.bound(jn, np.where(np.isnan(dl), -np.inf, dl), np.ones(live.size))
        better = b < best
        kind[live[better]] = RADIAL_BOX
        S[live[better]] = (sgn[better] * (j + 1)).astype(np.int8)
        best[better] = b[better]
    kind_live = kind[live]
    U[live[kind_live == VECTOR]] = bu[kind_live == VECTOR]
    S[live[kind_live != RADIAL_BOX]] = 0
    bound[live] = best
    return kind, U, S, bound


def _R_points(B, P) -> np.ndarray:
    """``R`` at float points (n, 2N+2); ``-inf`` outside F3 and the navigation region (``J >=
    delta``) (floats, a margin of 1e-9)."""
    L = B.L
    V = B.ev.pieces_at(P)
    psel, pinv = B.ev.point_selectors(np.zeros(P.shape[0], dtype=np.int64))
    with np.errstate(all="ignore"):
        F = np.stack(compose.field(L, V, B.kappa, psel, pinv), axis=1)
        x = P[:, B.q:] + np.asarray(B.off)[None, :]
        px = x @ np.asarray(B.Phi).T
        N = V[L.gxJ[0]] * px[:, 0] + V[L.gxJ[1]] * px[:, 1]
        R = B.kappa**2 * V[L.J] * N / np.sum(F * F, axis=1)
    ok = np.isfinite(R)
    for kk in range(B.P):
        ok &= V[L.beta[kk]] >= B.eps * (1 + 1e-9)
    ok &= V[L.J] >= max(B.j_floor, B.ev.region.delta) * (1 + 1e-9)  # and the NF region's J
    c, r = B.ev.region.disc_center, B.ev.region.disc_radius / (1 + 1e-9)
    ok &= (P[:, B.q] - c[0]) ** 2 + (P[:, B.q + 1] - c[1]) ** 2 <= r * r
    return np.where(ok, R, -np.inf)


def _widest(lo, hi) -> np.ndarray:
    return np.argmax(hi - lo, axis=1).astype(np.uint8)


class _Part:
    """One tree's no-critical-point leaves and their refinement (FAR over (q, x), NEAR over
    (a, x)): boxes ``(leaf row, local id)``, per leaf the local splits ``(parent, dim)``."""

    def __init__(self, B, tree):
        self.B, self.tree = B, tree
        lo, hi, _ = tree.boxes()
        claims = tree.claims
        q = tree.dim - 2
        is_v = (claims == NO_CRITICAL) | np.isin(claims, SADDLES)
        vrow = np.cumsum(is_v) - 1
        # the HC4 claim's leaves hold no critical point either (no recorded u); FAR's covered
        # leaves are not listed: their points lie in NEAR's leaves
        self.leaves = np.flatnonzero(np.isin(claims, (NO_CRITICAL, RADIAL, NO_CRITICAL_HC4)))
        n = self.leaves.size
        self.urec = np.zeros((n, q))
        nc = claims[self.leaves] == NO_CRITICAL
        self.urec[nc] = tree.vectors[vrow[self.leaves[nc]]]
        self.blo, self.bhi = lo[self.leaves].copy(), hi[self.leaves].copy()
        self.owner, self.local = np.arange(n), np.zeros(n, dtype=np.int64)
        self.splits: dict[int, list] = {}
        self.kind, self.S = np.zeros(n, dtype=np.int8), np.zeros(n, dtype=np.int8)
        self.U, self.bound = np.zeros((n, q), dtype=np.float32), np.zeros(n)
        for a in range(0, n, BATCH):
            s = slice(a, a + BATCH)
            self.kind[s], self.U[s], self.S[s], self.bound[s] = _evaluate(
                B, self.blo[s], self.bhi[s], self.urec[s])

    def split(self, open_):
        """Bisect the boxes ``open_`` (the navigation record's split rule); re-evaluate."""
        dims = _widest(self.blo[open_], self.bhi[open_])
        r = np.arange(open_.size)
        mid = split_point(self.blo[open_, dims], self.bhi[open_, dims])
        # the lower half replaces the box, the upper half is appended
        nlo, nhi = self.blo[open_].copy(), self.bhi[open_].copy()
        nlo[r, dims] = mid
        self.bhi[open_, dims] = mid
        new_local = np.empty(open_.size, dtype=np.int64)
        for i, b in enumerate(open_):
            sp_ = self.splits.setdefault(int(self.owner[b]), [])
            k = len(sp_)
            sp_.append((int(self.local[b]), int(dims[i])))
            self.local[b] = 2 * k + 1
            new_local[i] = 2 * k + 2
        m, q = open_.size, self.U.shape[1]
        self.blo, self.bhi = np.concatenate([self.blo, nlo]), np.concatenate([self.bhi, nhi])
        self.owner = np.concatenate([self.owner, self.owner[open_]])
        self.local = np.concatenate([self.local, new_local])
        self.kind = np.concatenate([self.kind, np.zeros(m, dtype=np.int8)])
        self.U = np.concatenate([self.U, np.zeros((m, q), dtype=np.float32)])
        self.S = np.concatenate([self.S, np.zeros(m, dtype=np.int8)])
        self.bound = np.concatenate([self.bound, np.zeros(m)])
        redo = np.concatenate([open_, np.arange(self.blo.shape[0] - m, self.blo.shape[0])])
        self.kind[redo], self.U[redo], self.S[redo], self.bound[redo] = _evaluate(
            self.B, self.blo[redo], self.bhi[redo], self.urec[self.owner[redo]])
        return redo

    def model_point(self, z) -> np.ndarray:
        """A box point in the model frame ``(q, x)`` (``q_j = a_j + x`` for NEAR)."""
        z = np.array(z, dtype=np.float64)
        if self.B.relative:
            q = z.size - 2
            z[:q] += np.tile(z[q:], q // 2)
        return z

    def record(self) -> tuple[dict, np.ndarray]:
        """The tree's part of the record, and its per-leaf bounds."""
        order = np.lexsort((self.local, self.owner))  # leaf order, then local id
        kind, U, S = self.kind[order], self.U[order], self.S[order]
        per_leaf = np.full(self.leaves.size, -np.inf)
        np.maximum.at(per_leaf, self.owner[order], self.bound[order])
        sp = self.splits
        return {
            "leaves": _b64(self.leaves, "<i4"),
            "n_leaves": int(self.leaves.size),
            "refined": [{"leaf": int(k), "split_parent": _b64([p for p, _ in sp[k]], "<i4"),
                         "split_dim": _b64([d for _, d in sp[k]], "u1")} for k in sorted(sp)],
            "kinds": _b64(kind, "i1"),
            "vectors": _b64(U[kind == VECTOR], "<f2"),  # any u != 0 is valid: float16 suffices
            "radial": _b64(S[kind == RADIAL_BOX], "i1"),
            "leaf_bounds": _b64(per_leaf, "<f8"),
        }, per_leaf


def off_saddle(prepared, nav_record, *, j_floor, grad_floor, delta, epsilon, seed=0,
               budget_s: float | None = None, max_boxes: int | None = None,
               gap: float | None = None, keep_unbounded: bool = False):
    """Bound ``sup R`` over F3 minus the navigation record's saddle and undecided leaves.

    A split record (:mod:`canav_verify.navigation.relative`) has two trees: FAR over ``(q, x)``
    and NEAR over ``(a, x)``, ``a_j = q_j - x``. The no-critical-point leaves of both are
    bounded (FAR's ``covered`` leaves are not: their points lie in NEAR's leaves), NEAR's with
    the evaluators compiled at ``q = a + x`` and the mean-value form's x-derivative at fixed a
    (``d/dx + sum_j d/dq_j``); the record lists NEAR's part under ``"near"``.

    Parameters
    ----------
    prepared : Prepared
    nav_record : dict
        The navigation prover's record (``{"tree": ...}``, and ``"near"`` for a split one).
    j_floor : float
        A lower bound of J on F3 (``delta`` for one robot, 0 for a team).
    grad_floor : float
        A proved lower bound of ``||grad_q J||`` on F3 (``inf_grad_J``'s sound side).
    delta : float
        The navigation region's ``J >= delta``.
    epsilon : float
        F3's ``beta'_ij >= epsilon``.
    seed : int
        The witness sampler's seed.
    budget_s, max_boxes, gap : float, int, float, optional
        The refinement stops when every box bound is within ``1 + gap`` of the witness side,
        after ``budget_s`` seconds, or when it has added ``max_boxes`` boxes to the leaves of
        both trees (default: :data:`BUDGET_S`, :data:`MAX_BOXES`, :data:`GAP`).
    keep_unbounded : bool
        Keep every leaf in the record when the sound side is +inf (default: an upper side of
        +inf claims nothing, so the record is then ``{"format", "sup_R_upper": "inf"}``: 17 MB
        less on paper-fig3); the tests of the per-leaf replay set it.

    Returns
    -------
    tuple of (dict, dict, tuple) or None
        ``(record, summary, witness point)``: the record the checker replays (:data:`FORMAT`),
        the summary (sound and witness sides of ``sup R``, boxes, refinement, seconds) and the
        witness ``(q, x)`` in the model frame (None when no point of the region was sampled);
        None without a tree, or when no tree has a leaf free of critical points (a budget too
        small to decide any box: the statement would be about an empty set).
    """
    t0 = time.perf_counter()
    budget_s = BUDGET_S if budget_s is None else float(budget_s)
    max_boxes = MAX_BOXES if max_boxes is None else int(max_boxes)
    gap = GAP if gap is None else float(gap)
    tree_d = (nav_record or {}).get("tree")
    if not tree_d:
        return None
    near_d = nav_record.get("near")
    region = navigation_region(prepared, delta=float(delta))
    kappa = prepared.workspace.navigation.kappa

    def bounds(ev):
        return _Bounds(prepared, ev, kappa, j_floor=j_floor, epsilon=epsilon,
                       grad_floor=grad_floor)

    parts = [_Part(bounds(ClaimEvaluators(region)), NavigationTree.from_dict(tree_d))]
    if near_d is not None:
        parts.append(_Part(bounds(RelativeEvaluators(region)),
                           NavigationTree.from_dict(near_d["tree"])))
    n_leaves = sum(P.leaves.size for P in parts)
    if n_leaves == 0:
        return None
    rng = np.random.default_rng(seed)
    best_R, best_p = -np.inf, None

    def sample(P, idx):
        nonlocal best_R, best_p
        if not idx.size:
            return
        dim = P.tree.dim
        pts = [split_point(P.blo[idx], P.bhi[idx])]
        for _ in range(SAMPLES):
            pts.append(P.blo[idx] + rng.random((idx.size, dim)) * (P.bhi[idx] - P.blo[idx]))
        top = idx[np.argsort(-P.bound[idx])][:CORNERS]  # the sup may sit on a box's boundary
        for c in range(2 ** dim):
            bits = (c >> np.arange(dim)) & 1
            pts.append(np.where(bits[None, :] == 1, P.bhi[top], P.blo[top]))
        Z = np.concatenate(pts)
        R = _R_points(P.B, Z)
        k = int(np.argmax(R))
        if R[k] > best_R:
            best_R, best_p = float(R[k]), P.model_point(Z[k])

    for P in parts:
        sample(P, np.flatnonzero(P.kind != MISS))
    rounds = 0
    while True:
        target = max(best_R, 0.0) * (1 + gap)
        opens = [np.flatnonzero((P.kind != MISS) & (P.bound > target)) for P in parts]
        added = sum(P.blo.shape[0] - P.leaves.size for P in parts)
        room = min(BATCH, max_boxes - added)  # each split adds one box
        if not sum(o.size for o in opens) or time.perf_counter() - t0 > budget_s or room <= 0:
            break
        rounds += 1
        # the largest bounds of both trees first; among equal ones (+inf) the largest boxes
        # (a box over (a, x) has the volume of its image over (q, x): the shear's det is 1)
        b = np.concatenate([P.bound[o] for P, o in zip(parts, opens, strict=True)])
        vol = np.concatenate([np.prod(P.bhi[o] - P.blo[o], axis=1)
                              for P, o in zip(parts, opens, strict=True)])
        which = np.concatenate([np.full(o.size, i) for i, o in enumerate(opens)])
        idx = np.concatenate(opens)
        pick = np.lexsort((-vol, -b))[:room]
        for i, P in enumerate(parts):
            sel = idx[pick[which[pick] == i]]  # largest bound first, as in one tree
            if sel.size:
                redo = P.split(sel)
                sample(P, redo[P.kind[redo] != MISS])
    rec_far, lb_far = parts[0].record()
    per_leaf = [lb_far]
    record = {"format": FORMAT, **rec_far}
    if len(parts) > 1:
        rec_near, lb_near = parts[1].record()
        per_leaf.append(lb_near)
        record["near"] = rec_near  # NEAR's leaves: boxes over (a, x)
    allb = np.concatenate(per_leaf)
    sup = max(float(allb.max()), 0.0)
    # JSON has no infinity (the writer would make it null): an unbounded sup is "inf"
    record["sup_R_upper"] = float(sup) if math.isfinite(sup) else "inf"
    if not (math.isfinite(sup) or keep_unbounded):  # sup R <= +inf claims nothing
        record = {"format": FORMAT, "sup_R_upper": "inf", "leaves_recorded": False}
    n_boxes = [int(P.kind.size) for P in parts]
    summary = {"sup_R_upper": sup, "sup_R_lower": best_R, "boxes": sum(n_boxes),
               "boxes_meeting_F3": int(sum(np.count_nonzero(P.kind != MISS) for P in parts)),
               "leaves": int(n_leaves), "refined_leaves": sum(len(P.splits) for P in parts),
               "rounds": rounds, "gap_target": gap,
               "converged": bool(sup <= max(best_R, 0.0) * (1 + gap)),
               "seconds": time.perf_counter() - t0}
    if len(parts) > 1:
        summary.update(near_leaves=int(parts[1].leaves.size), near_boxes=n_boxes[1])
    return record, summary, best_p
