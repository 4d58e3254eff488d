"""Claim (c) along per-robot rotations about the target: ``saddle_angular``.

Let ``V_j`` be the vector field that turns robot j about x, ``V_j q_j = A (q_j - x)`` (A the
90-degree rotation, every other coordinate and x fixed), and ``W = sum_j w_j V_j`` for weights
``w``. The flow ``c(s)`` of W through a point p turns robot j by the angle ``s w_j`` about x
with its distance ``||q_j - x||`` unchanged, so every sensing term of J (eq 14, a function of
``||q_j - x||``) is constant along c. At a critical point p of psi (grad psi(p) = 0),

    eta^T hess psi(p) eta = (psi o c)''(0) = (W W psi)(p),     eta = c'(0) = (w_j A (q_j - x))_j

(the term ``grad psi . c''(0)`` vanishes). So ``Q_w = W W psi < 0`` on a box B (x in B's
x-range) makes every critical point in B a strict saddle, with ``eta != 0`` (``eta^T H eta <
0``); this needs no enclosure of hess J and no fixed Cartesian direction. Composed from closed
forms (:func:`angular_layout`):

    Q_w = (W W G) / J - ((W G) / J)^2 - (1/kappa) sum_k [(W W b_k) / b_k - ((W b_k) / b_k)^2]

with G the pair terms ``g_ij(r_ij)`` (eq 15), ``r_ij^2 = D_ij = ||q_i - q_j||^2`` and the
``b_k = beta'_k`` (eq 13). For a pair (i, j), ``V_i D_ij = -V_j D_ij =: s_ij`` and ``V_i V_i D_ij
= -V_i V_j D_ij = V_j V_j D_ij =: t_ij`` (a rigid rotation keeps ``D_ij``), so ``W D_ij = (w_i -
w_j) s_ij``, ``W W D_ij = (w_i - w_j)^2 t_ij``, and by the chain rule, with ``f = g_ij``,

    W G_ij = f'/(2r) W D,    W W G_ij = (f'' - f'/r)/(4 r^2) (W D)^2 + f'/(2r) W W D.

A robot-obstacle or boundary factor b involves one robot i: ``W b = w_i V_i b``, ``W W b = w_i^2
V_i V_i b``; a robot-robot factor is ``D_ij - (r_i + r_j)^2``. The equal weights ``w = 1`` (the
rigid orbit about x, which keeps J) leave only the obstacle and boundary factors: the claim is
then ``d^2/dt^2 log beta'(R_t q) > 0``. J's collinear saddles (N >= 2) are negative along the
counter-rotation of the robots, the far-field saddles near R' along the orbit (measured, README).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

__all__ = ["AngularLayout", "angular_layout", "angular_quad", "in_target_frame", "turn_field"]


def turn_field(model, j: int, expr) -> sp.Expr:
    """``V_j expr``: the derivative of ``expr`` as robot j turns about x (expanded)."""
    qx, qy = model.robot(j)
    ax, ay = qx - model.x[0], qy - model.x[1]
    return sp.expand(sp.diff(expr, qx) * (-ay) + sp.diff(expr, qy) * ax)


def in_target_frame(model, expr) -> sp.Expr:
    """A polynomial ``expr`` rewritten in ``a_j = q_j - x``: a sum of monomials of the
    ``a_j``, each times its coefficient (a factored polynomial in x), ``a_j`` left unexpanded.

    Equal to ``expr``; its natural interval extension is much tighter than the expanded one's
    (``V_i D_ij = 2 (a_j x a_i)`` instead of twelve monomials of q and x).
    """
    a = []
    back = {}
    for j in range(model.N):
        qx, qy = model.robot(j)
        sx, sy = sp.Dummy(f"ax{j}"), sp.Dummy(f"ay{j}")
        a += [(qx, sx + model.x[0]), (qy, sy + model.x[1])]
        back[sx], back[sy] = qx - model.x[0], qy - model.x[1]
    e = sp.expand(sp.sympify(expr).subs(a, simultaneous=True))
    if e == 0:
        return sp.Integer(0)
    poly = sp.Poly(e, *back.keys())
    out = sp.Integer(0)
    for mon, coef in poly.terms():
        term = sp.factor(coef)
        for sym, k in zip(back.keys(), mon, strict=True):
            term = term * back[sym] ** k
        out += term
    return out


@dataclass(frozen=True)
class AngularLayout:
    """The pieces of ``Q_w`` (see the module docstring).

    Attributes
    ----------
    exprs : tuple of sympy.Expr
        ``J`` first, then per robot pair ``p1 = f'/(2r), p2 = (f'' - f'/r)/(4 r^2), s, t`` (four
        entries), then per beta' factor ``b, V b, V V b`` (three entries; for a robot-robot
        factor ``V b = s``, ``V V b = t`` of its pair).
    pairs : tuple of (i, j)
        The robot pairs of J's pair terms, in order.
    factors : tuple of (i, j)
        Pair keys of beta' (j > N - 1: an obstacle or the boundary), in the record's order.
    """

    exprs: tuple
    pairs: tuple
    factors: tuple
    n_robots: int

    def pair_at(self, p: int) -> int:
        """Index of pair p's first piece."""
        return 1 + 4 * p

    def factor_at(self, k: int) -> int:
        """Index of factor k's first piece."""
        return 1 + 4 * len(self.pairs) + 3 * k


def angular_layout(model) -> AngularLayout | None:
    """The :class:`AngularLayout` of a symbolic Model, or None when J has a term that turning a
    robot about x changes other than a pair term (eq 51's noise terms)."""
    if model._noise_terms:
        return None
    N = model.N
    pairs = []
    r = sp.Symbol("r", positive=True)
    exprs = [model.J]
    for t in model._radials:
        if t.x_sign != 0:
            # a sensing term: a function of ||q_j - x|| only, constant along every V_j
            (j, _), = t.blocks
            if turn_field(model, j, t.n2) != 0:
                return None
            continue
        (i, si), (j, sj) = t.blocks
        if (si, sj) != (1, -1) or not i < j < N:
            return None
        n = sp.sqrt(t.n2)
        f1, f2 = t.f1.subs(n, r), t.f2.subs(n, r)
        if f1.has(n) or f2.has(n) or (f1.free_symbols | f2.free_symbols) - {r}:
            return None
        p1 = sp.factor(sp.together(f1 / (2 * r)))
        p2 = sp.factor(sp.together((f2 - f1 / r) / (4 * r**2)))
        s = turn_field(model, i, t.n2)
        tt = turn_field(model, i, s)
        pairs.append((i, j))
        exprs += [p1.subs(r, n), p2.subs(r, n), in_target_frame(model, s),
                  in_target_frame(model, tt)]
    factors = tuple(model.pair_keys)
    for i, j in factors:
        b = model.beta_terms[(i, j)]
        vb = turn_field(model, i, b)
        exprs += [b, in_target_frame(model, vb), in_target_frame(model, turn_field(model, i, vb))]
    return AngularLayout(tuple(exprs), tuple(pairs), factors, N)


def angular_quad(T: AngularLayout, v, kappa, w, const) -> tuple:
    """``(P, S)`` with ``Q_w = P - S^2`` (see the module docstring), ``S = W G / J``.

    ``v`` holds the pieces of ``T`` (point values or enclosures on a box), ``w`` the weights
    (floats or per-box float arrays), ``const(a)`` must enclose the float ``a`` exactly; any
    arithmetic with ``+ - *`` and ``/``. The caller bounds ``sup P - inf S^2``.
    """
    N = T.n_robots
    ws = [const(w[j]) for j in range(N)]
    dw = {}
    for i in range(N):
        for j in range(i + 1, N):
            dw[(i, j)] = ws[i] - ws[j]
    J = v[0]
    WG, WWG = 0.0, 0.0
    for p, (i, j) in enumerate(T.pairs):
        k = T.pair_at(p)
        p1, p2, s, t = v[k], v[k + 1], v[k + 2], v[k + 3]
        d = dw[(i, j)]
        WD = d * s
        WG = p1 * WD + WG
        WWG = p2 * (WD * WD) + p1 * ((d * d) * t) + WWG
    lb = 0.0
    for kk, (i, j) in enumerate(T.factors):
        k = T.factor_at(kk)
        b, vb, vvb = v[k], v[k + 1], v[k + 2]
        if j < N:
            d = dw[(i, j)]
            Wb, WWb = d * vb, (d * d) * vvb
        else:
            Wb, WWb = ws[i] * vb, (ws[i] * ws[i]) * vvb
        y = Wb / b
        lb = WWb / b - y * y + lb
    P = WWG / J - lb / kappa
    return P, WG / J
