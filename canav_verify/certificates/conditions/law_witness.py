"""A witness search per control law for the moving-target condition (issue 16).

Each law's ``log10 mu_min`` (:mod:`.moving_target`) has the witness side ``log10 R(w) - log10
c(w)`` at a point ``w`` of F3. ``R0``'s branch and bound finds a point where ``R0 = J (grad_x
J)^T Phi x / ||grad_q J||^2`` is large, which need not be where the law's own ratio is: on
ref-two-robots-one-obstacle R at R0's witness is 3.9e-5. This module maximises each law's
own objective over F3::

    psi:        ln R                                   (c = 1)
    scheduled:  ln R - ln phi                          (c = phi)
    paper:      ln R - ln phi - ln(1 - w)              (c = phi (1 - w))

with ``R = J N / ||grad_q J - (J/kappa) grad beta'/beta'||^2``, ``N = (grad_x J)^T Phi x``,
``ln phi = ln J - ln(J^kappa + beta') / kappa`` and ``ln(1 - w) = ln beta' - ln(J^kappa +
beta')`` (log space: the paper's law reaches ``10^5000``). Starts: the caller's points (R0's
witness, the navigation record's numerical critical points of psi, where ``R`` is unbounded),
the structured seeds of :mod:`canav_verify.bounds.seeds` (collinear chains, the sensing ring,
robots touching obstacles and the boundary), pair-edge seeds (a pair ``d_ij - t`` apart on the
sensing ring: ``J -> 0`` inside F3, where ``phi -> 0``), then seeded uniform samples; the best
starts and the best samples are polished by SLSQP under F3's float margin (twice more from each
law's best point) and pulled back onto points certainly in F3.

Only points are returned (never a value): :func:`.moving_target.derive` evaluates each law at
60 digits at the better of R0's witness and this point, and the checker re-evaluates it in arb
and asks the point to be certainly in F3. Deterministic for a seed (no clock).
"""

from __future__ import annotations

import itertools
import math
import warnings
from fractions import Fraction

import numpy as np
import scipy.optimize as so

from canav_verify.bounds import _compile
from canav_verify.bounds.seeds import SeedGeometry, seed_points
from canav_verify.certificates.conditions.lemma4 import F3
from canav_verify.certificates.conditions.moving_target import LAWS, law_pieces
from canav_verify.certificates.paper_regions import region_of
from canav_verify.errors import CanavError
from canav_verify.symbolic.spec import exact

__all__ = ["N_SAMPLES", "N_STARTS", "law_objectives", "search_laws"]

N_SAMPLES = 4096
"""Uniform samples of F3's root box (the certainly feasible ones are ranked)."""
N_STARTS = 6
"""Best starts polished per law, and as many of the best uniform samples."""
MAXITER = 100
"""SLSQP iterations per start."""
REPOLISH = 2
"""Restarts of SLSQP from each law's best point."""


def law_objectives(V, kappa: float) -> dict:
    """Each law's natural-log objective from ``V = [J, N, D2, beta']`` (arrays; ``-inf`` where
    ``R <= 0`` or a piece is not positive)."""
    J, N, D2, B = (np.asarray(v, dtype=float) for v in V)
    with np.errstate(all="ignore"):
        ok = (J > 0) & (N > 0) & (D2 > 0) & (B > 0) & np.isfinite(J * N * D2 * B)
        lnJ, lnB = np.log(J), np.log(B)
        lr = lnJ + np.log(N) - np.log(D2)
        lnD = np.logaddexp(kappa * lnJ, lnB)  # ln(J^kappa + beta')
        ln_phi = lnJ - lnD / kappa
        out = {"psi": lr, "scheduled": lr - ln_phi, "paper": lr - ln_phi - (lnB - lnD)}
    return {k: np.where(ok & np.isfinite(v), v, -np.inf) for k, v in out.items()}


def _file_exact_box(p, names, center):
    """The tiny box around the exact point ``fl(p + c) - c`` (what the certificate denotes)
    and the file-frame floats."""
    lo, hi, f = np.empty(p.size), np.empty(p.size), np.empty(p.size)
    for k, n in enumerate(names):
        c = float(center[0 if n.endswith("x") else 1])
        f[k] = float(p[k]) + c
        e = Fraction(float(f[k])) - Fraction(c)
        v = float(e)
        lo[k] = v if Fraction(v) <= e else math.nextafter(v, -math.inf)
        hi[k] = v if Fraction(v) >= e else math.nextafter(v, math.inf)
    return lo, hi, f


def _file_point(f, names) -> dict:
    d = dict(zip(names, (float(v) for v in f), strict=True))
    n = sum(1 for k in names if k.startswith("q")) // 2
    return {"q": [[d[f"q{i}x"], d[f"q{i}y"]] for i in range(n)], "x": [d["xx"], d["xy"]]}


class _Search:
    def __init__(self, prepared, region, *, epsilon):
        self.region, self.names = region, region.names
        self.kappa = float(prepared.workspace.navigation.kappa)
        self.F = _compile.point_function(region.symbols, law_pieces(prepared, epsilon=epsilon))
        self.free = region.lo < region.hi

    def values(self, P) -> dict:
        P = np.atleast_2d(P)
        with np.errstate(all="ignore"):
            V = self.F(P)
        return law_objectives(V.T, self.kappa)

    def _fd(self, func, x0):
        """``z -> (value, gradient)`` of ``func`` (points -> values) on the free coordinates,
        forward differences in one vectorised call, memoised on ``z``."""
        free = np.flatnonzero(self.free)
        memo = {}

        def both(z):
            key = z.tobytes()
            if key not in memo:
                h = 1.5e-8 * np.maximum(1.0, np.abs(z))
                P = np.repeat(x0[None, :], z.size + 1, axis=0)
                P[:, free] = z
                P[1 + np.arange(z.size), free] += h
                v = func(P)
                g = np.where(np.isfinite(v[1:]) & np.isfinite(v[0]), (v[1:] - v[0]) / h, 0.0)
                memo.clear()
                memo[key] = (float(v[0]) if np.isfinite(v[0]) else -1e300, g)
            return memo[key]

        return both

    def polish(self, x0, law):
        """SLSQP from a feasible ``x0`` under F3's float margin; the last certainly feasible
        point on the segment back to ``x0``."""
        region, free = self.region, self.free
        lo, hi = region.lo[free], region.hi[free]
        obj = self._fd(lambda P: self.values(P)[law], x0)
        con = self._fd(lambda P: np.nan_to_num(region.margin(P), nan=-1e300), x0)
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            try:
                res = so.minimize(lambda z: -obj(z)[0], x0[free], jac=lambda z: -obj(z)[1],
                                  method="SLSQP", bounds=list(zip(lo, hi, strict=True)),
                                  constraints=[{"type": "ineq", "fun": lambda z: con(z)[0],
                                                "jac": lambda z: con(z)[1]}],
                                  options={"maxiter": MAXITER, "ftol": 1e-12})
                p = x0.copy()
                p[free] = np.clip(res.x, lo, hi)
            except (ValueError, FloatingPointError, OverflowError):
                return x0
        if not np.all(np.isfinite(p)):
            return x0
        t = np.concatenate([[1.0], (1.0 - 0.5 ** np.arange(1, 30))[::-1]])
        pts = x0[None, :] + t[:, None] * (p - x0)[None, :]
        ok = region.feasible(pts)
        return pts[np.argmax(ok)] if ok.any() else x0


def _edge_seeds(g: SeedGeometry, names) -> np.ndarray:
    """A pair ``d_ij - t`` apart on the sensing ring around ``x`` (radial offsets ``+-(1, 10, 100)
    t^2``), the
    other robots on the ring opposite (model frame, F3's order). There ``J -> 0`` while the pair
    stays closer than ``d_ij`` (so the point is in F3, not in ``F_d``): ``phi -> 0`` and
    ``N``, ``||grad_q psi||`` vanish with the offsets, so the scheduled and paper laws' ratios grow
    without bound (ref-two-robots-one-obstacle: ``J = 1.5e-8`` at the best point found without
    these seeds)."""
    N, rows = g.n_robots, []
    if N < 2:
        return np.empty((0, len(names)))
    c, rho = np.array(g.target[0]), g.target[1] * (1 - 1e-9)
    x_pts = [c] + [c + rho * np.array(u) for u in ((1, 0), (-1, 0), (0, 1), (0, -1))]
    for (i, j), d in g.d.items():
        for t in (1e-2, 1e-3):
            if not d - t < 2 * g.r_s:
                continue
            theta = 2 * math.asin((d - t) / (2 * g.r_s))
            for x in x_pts:
                for phase in np.pi * np.arange(8) / 4:
                    for si, sj in itertools.product((1, 10, 100, -1, -10, -100), repeat=2):
                        pos = np.empty((N, 2))
                        others = [k for k in range(N) if k not in (i, j)]
                        for k, a, rad in [(i, phase, g.r_s + si * t * t),
                                          (j, phase + theta, g.r_s + sj * t * t)] + [
                                (k, phase + np.pi + 2 * np.pi * (m + 1) / (len(others) + 2),
                                 g.r_s) for m, k in enumerate(others)]:
                            pos[k] = x + rad * np.array([math.cos(a), math.sin(a)])
                        row = {f"q{k}{c}": pos[k][a] for k in range(N) for a, c in
                               enumerate("xy")}
                        row.update(xx=x[0], xy=x[1])
                        rows.append([row[n] for n in names])
    return np.array(rows, dtype=float).reshape(-1, len(names))


def search_laws(prepared, *, delta, epsilon, seed: int, starts=()) -> dict:
    """Each law's best point of F3 (file frame, ``{"q": [[x, y], ...], "x": [x, y]}``), or None.

    Parameters
    ----------
    prepared : Prepared
    delta, epsilon : float
    seed : int
        Seed of the uniform samples (deterministic for a seed).
    starts : sequence of array_like
        Extra start points in the model frame, in the order of F3's names (R0's witness, the
        navigation record's numerical critical points).

    Returns
    -------
    dict
        ``law -> point or None``; every point is certainly in F3 once written in the file's
        frame (its exact value ``fl(p + c) - c``).
    """
    region = region_of(prepared, F3, delta=exact(delta, "delta"), epsilon=exact(epsilon,
                                                                                "epsilon"))
    s = _Search(prepared, region, epsilon=exact(epsilon, "epsilon"))
    rows = [np.asarray(p, dtype=float).reshape(-1, region.dim) for p in starts]
    try:
        g = SeedGeometry.of(prepared, delta=float(delta), epsilon=float(epsilon))
        rows += [seed_points(g, region.names), _edge_seeds(g, region.names)]
    except CanavError:
        pass
    rng = np.random.default_rng(seed)
    rows.append(rng.uniform(region.lo, region.hi, size=(N_SAMPLES, region.dim)))
    P = np.concatenate(rows, axis=0)
    sampled = np.arange(P.shape[0]) >= P.shape[0] - N_SAMPLES
    keep = np.all(np.isfinite(P), axis=1)
    keep[keep] = region.feasible(P[keep])
    P, sampled = P[keep], sampled[keep]
    out = dict.fromkeys(LAWS)
    if P.shape[0] == 0:
        return out
    G = s.values(P)
    pool = []  # every law's starts and polished points: a point polished for one law may
    # be the best found for another
    for law in LAWS:
        g = G[law]
        ranked = np.argsort(-g, kind="stable")  # the best starts, and the best samples
        order = list(dict.fromkeys([*ranked[:N_STARTS], *ranked[sampled[ranked]][:N_STARTS]]))
        order = [k for k in order if np.isfinite(g[k])]
        pool += [P[k] for k in order] + [s.polish(P[k].copy(), law) for k in order]
    if not pool:
        return out
    for law in LAWS:  # restart from the law's best polished point (SLSQP stops early on
        # the narrow ridges near critical points of psi)
        for _ in range(REPOLISH):
            Q = np.array(pool)
            pool.append(s.polish(Q[int(np.argmax(s.values(Q)[law]))].copy(), law))
    kept, files = [], []
    for p in pool:
        lo, hi, f = _file_exact_box(p, region.names, prepared.center)
        inside, _ = region.classify(lo[None, :], hi[None, :])
        if bool(inside[0]):
            kept.append(0.5 * (lo + hi))
            files.append(f)
    if not kept:
        return out
    V = s.values(np.array(kept))
    for law in LAWS:
        k = int(np.argmax(V[law]))
        if np.isfinite(V[law][k]):
            out[law] = _file_point(files[k], region.names)
    return out
