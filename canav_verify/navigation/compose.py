"""The scaled field and curvature composed from their pieces (any arithmetic with + - * /).

The pieces are the model's own subexpressions: ``J``, ``grad J``, ``hess J``, each ``beta'_k``
and ``grad beta'_k`` (``hess beta'_k`` is a constant matrix), and per robot ``e_j`` and
``e_j . grad_j J``. Composing them is the natural interval extension of the forms of
:class:`canav_verify.symbolic.psi.PsiModel` (the tests check the composition against those
SymPy forms), written once for every arithmetic: numpy floats (guides), the engine's float
intervals and the re-check's arb intervals. With shell mask S, robot i's weight is
``W_i = prod_{k in S, i in k} beta'_k`` and ``R_ik = W_i / beta'_k`` is computed without a
division when ``k`` is in S.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from canav_verify.symbolic.functions import UnitX, UnitY

__all__ = ["PieceLayout", "curvature", "field", "piece_layout", "radial"]


@dataclass(frozen=True)
class PieceLayout:
    """Where each piece sits in the flat list of piece expressions.

    Attributes
    ----------
    exprs : tuple of sympy.Expr
    n : int
        ``2N``.
    pairs : tuple
        Pair keys (mask bit order).
    J, gJ, beta, gb, HJ, along, e : indices into ``exprs`` (``gb``: dict (k, c) -> index,
        nonzero entries only; ``HJ``: dict (a, b) -> index, a <= b).
    hb : dict
        ``(k, a, b) -> constant`` second derivatives of beta'_k (nonzero only).
    """

    exprs: tuple
    n: int
    pairs: tuple
    J: int
    gJ: tuple
    beta: tuple
    gb: dict
    HJ: dict
    along: tuple
    e: tuple
    hb: dict
    dgx: dict = None
    gxJ: tuple = ()


def piece_layout(model) -> PieceLayout:
    """The pieces of ``model`` (a symbolic Model) in a fixed order."""
    exprs = []

    def put(e):
        exprs.append(e)
        return len(exprs) - 1

    n = model.dim
    J = put(model.J)
    gJ = tuple(put(g) for g in model.grad_q_J_engine)
    pairs = model.pair_keys
    beta = tuple(put(model.beta_terms[k]) for k in pairs)
    gb, hb = {}, {}
    for kk, k in enumerate(pairs):
        g = model.grad_beta_terms[k]
        for c in range(n):
            if g[c] != 0:
                gb[(kk, c)] = put(g[c])
            for d in range(n):
                h = sp.diff(g[c], model.q[d])
                if h != 0:
                    if not h.is_number:
                        raise ValueError("hess beta'_k must be constant")
                    hb[(kk, c, d)] = float(h)
    HJ = {(a, b): put(model.hess_q_J[a, b]) for a in range(n) for b in range(a, n)}
    along, e = [], []
    gJe = model.grad_q_J_engine
    for j in range(model.N):
        qj = model.robot(j)
        a = (qj[0] - model.x[0], qj[1] - model.x[1])
        ux, uy = UnitX(*a), UnitY(*a)
        # e_j . grad_j J expanded with ux^2 = 1 - uy^2. nav4's tighter _along (functions kept
        # unexpanded) changed the shared subexpressions of the compiled pieces so that eq 51's
        # grad J became whole-line on every box touching the base station (a removable
        # Heaviside(r - 1) * q/r at r = 0), and the small noise world no longer closed
        if model._noise_terms:
            al = sp.expand(ux * gJe[2 * j] + uy * gJe[2 * j + 1])
            along.append(put(sp.expand(al.subs(ux**2, 1 - uy**2))))
        else:
            along.append(put(_along(model, j, ux, uy)))
        e.append((put(ux), put(uy)))
    dgx = {}
    for a in range(n):
        for m in range(2):
            d = sp.diff(model.grad_q_J[a], model.x[m])
            if d != 0:
                dgx[(a, m)] = put(d)
    gxJ = tuple(put(g) for g in model.grad_x_J_engine)
    return PieceLayout(tuple(exprs), n, pairs, J, gJ, beta, gb, HJ, tuple(along), tuple(e), hb,
                       dgx, gxJ)


def _along(model, j: int, ux, uy) -> sp.Expr:
    """``e_j . grad_j J`` term by term, nothing expanded (eq 14's terms ``f(||a||)``): robot j's
    sensing term gives ``f'`` exactly (``e_j . e_j = 1``), every other term ``s f' (u . e_j)``
    with ``u = a/||a||`` and ``da/dq_j = s I``. Its natural enclosure stays tight where the
    expanded form's (``sqrt`` of an expanded square) is not: at J's cone point with a second
    robot in pair range, the expanded piece bounded ``e_j . grad_j J`` by [-12, 17] instead of
    about [-16, -4] on paper-fig3 (orbit5). Not used for eq 51 (see ``piece_layout``)."""
    out = sp.Integer(0)
    qj = model.robot(j)
    own = (qj[0] - model.x[0], qj[1] - model.x[1])
    for t in model._radials:
        for k, sgn in t.blocks:
            if k != j:
                continue
            if tuple(t.a) == own and t.x_sign == -1:
                out += sgn * t.f1
            else:
                vx, vy = t.unit_engine
                out += sgn * t.f1 * (vx * ux + vy * uy)
    return out


class _Weights:
    """``W_i`` and ``R_ik`` for one set of pieces and mask selectors."""

    def __init__(self, L, v, sel, inv):
        self.L, self.v, self.sel, self.inv = L, v, sel, inv
        self._W, self._R = {}, {}

    def W(self, i):
        if i not in self._W:
            out = 1.0
            for kk, k in enumerate(self.L.pairs):
                if i in k:
                    out = self.sel(kk, self.v[self.L.beta[kk]]) * out
            self._W[i] = out
        return self._W[i]

    def R(self, i, kk):
        if (i, kk) not in self._R:
            out = self.inv(kk, self.v[self.L.beta[kk]])
            for k2, k in enumerate(self.L.pairs):
                if i in k and k2 != kk:
                    out = self.sel(k2, self.v[self.L.beta[k2]]) * out
            self._R[(i, kk)] = out
        return self._R[(i, kk)]


def field(L: PieceLayout, v, kappa, sel, inv) -> list:
    """``D_S (kappa grad J - J grad log beta')`` from piece values ``v``.

    ``sel(k, b)`` is ``b`` when pair k is in S and 1 otherwise; ``inv(k, b)`` is 1 when k is in
    S and ``1 / b`` otherwise.
    """
    w = _Weights(L, v, sel, inv)
    J = v[L.J]
    out = []
    for c in range(L.n):
        i = c // 2
        s = 0.0
        for kk in range(len(L.pairs)):
            if (kk, c) in L.gb:
                s = s + v[L.gb[(kk, c)]] * w.R(i, kk)
        out.append(kappa * w.W(i) * v[L.gJ[c]] - J * s)
    return out


def radial(L: PieceLayout, v, kappa, sel, inv, robot: int):
    """``e_j . D_S (...)`` in robot j's block (``e_j . e_j = 1`` exactly in ``along``)."""
    w = _Weights(L, v, sel, inv)
    ex, ey = (v[t] for t in L.e[robot])
    s = 0.0
    for kk, _ in enumerate(L.pairs):
        gx, gy = L.gb.get((kk, 2 * robot)), L.gb.get((kk, 2 * robot + 1))
        if gx is None and gy is None:
            continue
        t = 0.0
        if gx is not None:
            t = ex * v[gx] + t
        if gy is not None:
            t = ey * v[gy] + t
        s = s + t * w.R(robot, kk)
    return kappa * w.W(robot) * v[L.along[robot]] - v[L.J] * s


def _nonzero(c) -> bool:
    return bool(np.any(np.asarray(c) != 0.0))


def mean_value_dot(L: PieceLayout, v, vc, kappa, u, dz, relative: bool = False):
    """Mean-value enclosure of ``u . F`` (mask 0, ``F = kappa grad J - J grad log beta'``).

    ``u . F(c) + sum_b (u . dF/dq_b)(B) (q_b - c_b) + sum_m (u . dF/dx_m)(B) (x_m - c_m)`` with
    ``v`` the pieces on the box B, ``vc`` at its centre c, ``dz`` the enclosures of ``z - c``
    (q then x). ``dF/dq = (F grad J^T + C) / J`` (C the curvature of mask 0) and ``dF_a/dx_m =
    kappa d(grad J)_a/dx_m - (dJ/dx_m) (grad log beta')_a``. F must be differentiable on B
    (near J's cone point the derivative's enclosure is the whole line: the form gives nothing).
    ``relative``: B and c over ``(a, x)``, ``a_j = q_j - x`` (pieces at ``q = a + x``,
    :mod:`.relative`): then ``d/da_j = d/dq_j`` and ``d/dx_m`` at fixed a is ``dF/dx_m +
    sum_j dF/dq_{j,m}`` (the chain rule through ``q_j = a_j + x``).
    """
    def sel(k, b):
        return 1.0

    def inv(k, b):
        return 1.0 / b

    n = L.n
    Fc = field(L, vc, kappa, sel, inv)
    F = field(L, v, kappa, sel, inv)
    Cd = curvature(L, v, kappa, sel, inv)
    J = v[L.J]
    gl = []
    for c in range(n):
        s = 0.0
        for kk in range(len(L.pairs)):
            if (kk, c) in L.gb:
                s = s + v[L.gb[(kk, c)]] * inv(kk, v[L.beta[kk]])
        gl.append(s)
    out = 0.0
    for a in range(n):
        if _nonzero(u[a]):
            out = Fc[a] * u[a] + out
    qcol = []
    for b in range(n):
        col = 0.0
        for a in range(n):
            if _nonzero(u[a]):
                C = Cd[(min(a, b), max(a, b))]
                col = ((F[a] * v[L.gJ[b]] + C) / J) * u[a] + col
        qcol.append(col)
        out = col * dz[b] + out
    for m in range(2):
        col = 0.0
        for a in range(n):
            if _nonzero(u[a]):
                d = kappa * v[L.dgx[(a, m)]] if (a, m) in L.dgx else 0.0
                col = (d - v[L.gxJ[m]] * gl[a]) * u[a] + col
        if relative:  # d/dx at fixed a = d/dx at fixed q + sum_j d/dq_j (coordinate m)
            for b in range(m, n, 2):
                col = qcol[b] + col
        out = col * dz[n + m] + out
    return out


def radial_shell_dots(L: PieceLayout, v, robot: int) -> dict:
    """``e_j . grad_j beta'_k`` per pair k involving robot j."""
    ex, ey = (v[t] for t in L.e[robot])
    out = {}
    for kk, _ in enumerate(L.pairs):
        gx, gy = L.gb.get((kk, 2 * robot)), L.gb.get((kk, 2 * robot + 1))
        if gx is None and gy is None:
            continue
        t = 0.0
        if gx is not None:
            t = ex * v[gx] + t
        if gy is not None:
            t = ey * v[gy] + t
        out[kk] = t
    return out


def curvature(L: PieceLayout, v, kappa, sel, inv) -> dict:
    """``D_S (kappa J^2 hess psi) D_S`` upper triangle ``{(a, b): value}``."""
    w = _Weights(L, v, sel, inv)
    J = v[L.J]
    out = {}
    for a in range(L.n):
        for b in range(a, L.n):
            i, j = a // 2, b // 2
            hl = 0.0
            for kk, _ in enumerate(L.pairs):
                h = L.hb.get((kk, a, b))
                ga, gb_ = L.gb.get((kk, a)), L.gb.get((kk, b))
                if h is None and (ga is None or gb_ is None):
                    continue
                if h is not None:
                    hl = hl + h * (w.R(i, kk) * w.W(j))
                if ga is not None and gb_ is not None:
                    hl = hl - (v[ga] * v[gb_]) * (w.R(i, kk) * w.R(j, kk))
            out[(a, b)] = (kappa * (w.W(i) * w.W(j)) * (J * v[L.HJ[(a, b)]]
                                                        - v[L.gJ[a]] * v[L.gJ[b]])
                           - (J * J) * hl)
    return out
