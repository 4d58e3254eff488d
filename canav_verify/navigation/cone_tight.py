"""A joint bound of the cone claim's ``E`` (claim ``saddle_cone``, :mod:`.cone`) on a box.

:func:`.cone.cone_quad` encloses ``E`` term by term. Its first term ``Z^2 c2`` (Z and c2 each a
rational function of J, r, b, f', A, Y) is its weak point: on 2,000 open boxes of a paper-fig3 run
its enclosure had a median upper end of 1.4e5 against a sampled maximum of 29 (round 8). Here
the same ``E`` is bounded through three exact identities:

* ``Z^2 c2 = J^2 Y^2 G`` with ``G = c2 / D^2 = (v^2 + alpha v - u^2/kappa) / (u + v)^2``,
  ``D = kappa f' b - 2 J r``, ``u = -kappa f' b``, ``v = 2 J r`` and
  ``alpha = kappa A b^2 / (2 r)``; u, alpha and ``b = r^2 + b_offset`` are functions of the
  pair's distance r alone.
* ``grad_j beta'_k . t = grad_j beta'_k(q_j = x) . t``: each factor k has a constant isotropic
  Hessian ``h_k I`` in robot j's block (:mod:`.cone` checks it), so ``grad_j beta'_k = h_k (q_j -
  x) + grad_j beta'_k(q_j = x)``, and ``(q_j - x) . t = 0``. Hence ``Y = t . W`` with ``W =
  sum_{k != k*} grad_j beta'_k(q_j = x) / beta'_k``, ``|Y| <= ||W||`` (``||t|| = 1``) and
  ``y_k^2 <= ||grad_j beta'_k(q_j = x)||^2 / beta'_k^2``.
* ``J >= delta`` on the region (NF's claim is about its critical points alone).

For ``u >= u_lo`` with ``u_lo + v > 0``, ``alpha <= alpha_hi`` and ``c = max(u_lo, 0)^2 / kappa <=
u^2 / kappa``, ``G <= max(0, g(v))`` with ``g(v) = (v^2 + alpha_hi v - c) / (u_lo + v)^2`` (where
G > 0 its numerator only grows and its denominator only falls), and ``g'(v)`` has the sign of ``v
(2 u_lo - alpha_hi) + alpha_hi u_lo + 2 c``, linear in v: g rises to ``v* = (alpha_hi u_lo + 2 c)
/ (alpha_hi - 2 u_lo)`` (or for ever when ``alpha_hi <= 2 u_lo``) and falls after it. Its maximum over ``v in
[2 J_lo r_lo, 2 J_hi r_hi]`` is at v* clamped to that range: g is enclosed over an interval that
holds the clamped v* (computed in the arithmetic, so it holds it whatever the rounding). The
pair's r range is cut in :data:`PIECES` pieces, each with its own u, alpha, and J's range in
:data:`J_PIECES`, each with its own v range and ``J^2 <= J_hi^2`` of the piece. Then ``sup E <=
min(|Y|, ||W||)^2 max_pieces sup J^2 G + sup (kappa J (c0 + c1/rho_j + B) - J^2 sum_k h_k/b_k +
J^2 sum y_k^2)``. With 8 x 1 pieces, 100 boxes left open by a paper-fig3 run took 814 boxes to
close instead of 9,278 (see :data:`PIECES` for more).

The bound is written once for any arithmetic through a small adapter (:class:`ConeArith`): the
prover's float intervals, the checker's directed-rounding batch and its arb intervals.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["PIECES", "ConeArith", "cone_tight"]

# pieces of the pair distance's and of J's ranges (sup J^2 G per (r, J) piece). Round 8, subtrees of
# 300 boxes left open by a 2.5 M-box paper-fig3 run: without the joint bound 9,278 boxes for 100
# of them; (r, J) pieces 8 x 1: 3,078 for the 300, 16 x 1: 2,418, 32 x 1: 1,972, 32 x 4: 1,492,
# 64 x 4: 1,336; a 16,384-box batch of them took 1.6 s at 8 x 1, 2.2 s at 32 x 4, 2.6 s at 64 x 4
PIECES = 32
J_PIECES = 4


@dataclass(frozen=True)
class ConeArith:
    """The operations :func:`cone_tight` needs in one arithmetic.

    Attributes
    ----------
    make : callable
        ``make(lo, hi)``: the interval of float ends (arrays or floats, ``lo <= hi``).
    lo, hi : callable
        Outward float ends of an interval (numpy arrays, or floats for one box).
    sqrt : callable
        Enclosure of the square root of a non-negative interval.
    r_fun : callable
        ``r_fun(k, r)``: the enclosures of ``(A, f')`` (:attr:`.cone.ConeLayout.r_exprs` ``k``,
        ``k + 1``) over the interval r.
    """

    make: object
    lo: object
    hi: object
    sqrt: object
    r_fun: object


def _pt(ar, a):
    return ar.make(a, a)


def cone_tight(T, j: int, v, kappa: float, delta: float, ar: ConeArith,
               pieces: int | None = None, j_pieces: int | None = None):
    """An upper bound of ``E_j`` on the box (floats, per box), or None without a joint plan.

    Parameters
    ----------
    T : ConeLayout
    j : int
        The robot.
    v : list
        The enclosures of ``T.exprs`` on the box (in ``ar``'s arithmetic).
    kappa, delta : float
        The gain (an exact double) and NF's ``delta`` (``J >= delta`` on the region).
    ar : ConeArith
    pieces, j_pieces : int, optional
        Pieces of the pair distance's range and of J's (default :data:`PIECES`,
        :data:`J_PIECES`).
    """
    pieces = PIECES if pieces is None else int(pieces)
    j_pieces = J_PIECES if j_pieces is None else int(j_pieces)
    plan = T.plans[j]
    if plan is None or plan.pair is None or plan.r_fun is None:
        return None
    (ri, _A, Bi, _f1), star = plan.pair
    Jl0, Jh = ar.lo(v[0]), ar.hi(v[0])
    Jl = np.minimum(np.maximum(Jl0, delta), Jh)  # J >= delta on the region
    J = ar.make(Jl, Jh)
    ex, ey = v[plan.e[0]], v[plan.e[1]]
    Wx = Wy = Yt = ysq_t = ysq_w = sh = None
    w = iter(plan.w)
    for k, (b, _gx, _gy, h) in enumerate(plan.shells):
        bk = v[b]
        # -h/beta' <= -h/sup beta' where h > 0 (beta' > 0 in the region)
        term = _pt(ar, float(h)) / _pt(ar, ar.hi(bk)) if h > 0 else _pt(ar, float(h)) / bk
        sh = term if sh is None else sh + term
        if k == star:
            continue
        ix, iy = next(w)
        gx, gy = v[ix], v[iy]  # grad_j beta'_k at q_j = x
        y = (gy * ex - gx * ey) / bk
        wx, wy = gx / bk, gy / bk
        Wx = wx if Wx is None else Wx + wx
        Wy = wy if Wy is None else Wy + wy
        Yt = y if Yt is None else Yt + y
        ysq_t = y * y if ysq_t is None else ysq_t + y * y
        yw = wx * wx + wy * wy
        ysq_w = yw if ysq_w is None else ysq_w + yw
    if Wx is None:
        return None
    Wn = ar.hi(ar.sqrt(Wx * Wx + Wy * Wy))
    Ym = np.minimum(np.maximum(np.abs(ar.lo(Yt)), np.abs(ar.hi(Yt))), Wn)
    ysq = np.minimum(ar.hi(ysq_t), ar.hi(ysq_w))
    rl, rh = ar.lo(v[ri]), ar.hi(v[ri])
    JG = None  # sup J^2 max(0, G) over the (r, J) pieces
    for a in range(pieces):
        # the pieces share their float ends, the first starts at rl and the last ends at rh
        g = _piece(ar, plan, ar.make(*_cut(rl, rh, a, pieces)), Jl, Jh, kappa, j_pieces)
        JG = g if JG is None else np.maximum(JG, g)
    JJ = J * J
    Y2 = _pt(ar, Ym) * _pt(ar, Ym)
    zc2 = Y2 * _pt(ar, JG)
    Bs = _pt(ar, plan.c0) + _pt(ar, plan.c1) / _pt(ar, ar.hi(v[plan.rho]))
    rest = J * (Bs + v[Bi]) * kappa - JJ * sh + JJ * ar.make(np.zeros_like(ysq), ysq)
    up = ar.hi(zc2 + rest)
    return np.where(np.isnan(up), np.inf, up)


def _cut(lo, hi, a: int, n: int):
    """The a-th of n pieces of ``[lo, hi]`` (floats; neighbours share their ends exactly)."""
    p0 = np.minimum(lo + (hi - lo) * (a / n), hi)
    p1 = hi if a == n - 1 else np.minimum(lo + (hi - lo) * ((a + 1) / n), hi)
    return p0, p1


def _piece(ar, plan, r, Jl, Jh, kappa, j_pieces: int = 1):
    """Sound ``sup J^2 max(0, G)`` over the r piece and J in ``[Jl, Jh]`` cut in ``j_pieces``
    (floats, inf where it is not proved finite)."""
    A, f1 = ar.r_fun(plan.r_fun, r)
    b = r * r + _pt(ar, plan.b_offset)
    u = -(f1 * b) * kappa
    alpha = b * b * A * kappa / (r * 2.0)
    ul = ar.lo(u)
    ah = np.maximum(ar.hi(alpha), 0.0)
    U, AH = _pt(ar, ul), _pt(ar, ah)
    C = _pt(ar, np.maximum(ul, 0.0))  # u^2 >= max(u_lo, 0)^2
    C = C * C / kappa
    dn = AH - U * 2.0  # alpha_hi - 2 u_lo: g falls after v* when > 0
    k0 = AH * U + C * 2.0
    pos, rising = ar.lo(dn) > 0, ar.hi(dn) <= 0
    safe = ar.make(np.where(pos, ar.lo(dn), 1.0), np.where(pos, ar.hi(dn), 1.0))
    vs = k0 / safe
    rl, rh = ar.lo(r), ar.hi(r)
    out = None
    for c in range(j_pieces):
        j0, j1 = _cut(Jl, Jh, c, j_pieces)
        vl = ar.lo(_pt(ar, j0) * _pt(ar, rl) * 2.0)
        vh = ar.hi(_pt(ar, j1) * _pt(ar, rh) * 2.0)
        vl = np.minimum(np.maximum(vl, 0.0), vh)
        ok = ar.lo(U + _pt(ar, vl)) > 0  # u + v >= u_lo + v > 0: (u + v)^2 >= (u_lo + v)^2
        s0 = np.where(pos, np.clip(ar.lo(vs), vl, vh), np.where(rising, vh, vl))
        s1 = np.where(pos, np.clip(ar.hi(vs), vl, vh), vh)
        V = ar.make(s0, s1)
        UV = U + V
        g = ar.hi((V * V + AH * V - C) / (UV * UV))
        g = np.where(np.isnan(g) | np.logical_not(ok), np.inf, np.maximum(g, 0.0))
        jg = ar.hi(_pt(ar, j1) * _pt(ar, j1) * _pt(ar, g))
        jg = np.where(np.isnan(jg), np.inf, jg)
        out = jg if out is None else np.maximum(out, jg)
    return out
