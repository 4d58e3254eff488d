"""Claim (c) in centred (mean-value) form, from the third derivatives of J and log beta'.

On a box B with centre c (the split point) and no shell scaling (mask 0), the quadratic form
``Q(z) = eta^T M(z) eta`` of the curvature ``M = kappa J^2 hess psi = kappa (J H - g g^T) -
J^2 L`` (``H = hess_q J``, ``g = grad_q J``, ``L = hess_q log beta'``, z = (q, x)) satisfies

    Q(B) ⊆ Q(c) + sum_gamma dQ/dz_gamma (B) (z_gamma - c_gamma)

(mean value theorem; Clarke's for the pair terms, whose third derivative jumps at ``r = d_ij``:
the enclosure of ``Heaviside(d_ij - r)`` is [0, 1] there), with

    dQ = kappa (dJ H[eta, eta] + J dH[eta, eta] - 2 (g . eta) d(g . eta)) - 2 J dJ L[eta, eta]
         - J^2 dL[eta, eta].

The third derivatives come in closed form. Each term of J is ``f(n)``, ``n = ||a||``, ``u = a/n``,
``a`` affine in (q, x) with ``da/dq_k = s_k I`` and ``da/dx = s_x I`` (:mod:`canav_verify.symbolic
._terms`); then

    d^3 f / da_i da_j da_k = c1 u_i u_j u_k + c2 (delta_ij u_k + delta_ik u_j + delta_jk u_i),
    c1 = f''' - 3 f''/n + 3 f'/n^2,    c2 = f''/n - f'/n^2,

so ``d/dz_gamma (e^T hess_a f e) = s_gamma (c1 (u.e)^2 u_i + c2 (2 e_i (u.e) + (e.e) u_i))`` with
``e = sum_k s_k eta_k`` and ``i`` the coordinate of ``gamma``. Each ``beta'_k`` is quadratic
(constant Hessian ``h_k``), so with ``g_k = grad beta'_k``

    d/dq_c L[eta, eta] = sum_k 2 (g_k . eta)^2 g_kc / beta'_k^3
                         - (h_k[eta, eta] g_kc + 2 (h_k eta)_c (g_k . eta)) / beta'_k^2,

and ``L`` does not depend on x. The pieces (``c1``, ``c2``, ``u`` per term) are SymPy
expressions of the model (:func:`third_layout`); the tests check the composition against
``sympy.diff`` of ``eta^T M eta``. Composition works in any arithmetic with ``+ - *`` and ``/``
(the prover's float intervals, the re-check's arb); ``const(a)`` must enclose the float ``a``
exactly, so that every product of recorded floats is enclosed, not rounded.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from canav_verify.navigation import compose
from canav_verify.symbolic.functions import UnitX, UnitY

STRIDE = 7  # pieces per term in ThirdLayout.exprs

__all__ = ["STRIDE", "ThirdLayout", "quad_gradient", "saddle_mean_value", "saddle_radial",
           "third_layout"]


@dataclass(frozen=True)
class ThirdLayout:
    """The third-derivative pieces of J's terms.

    Attributes
    ----------
    exprs : tuple of sympy.Expr
        Per term ``c1, c2, u_x, u_y, A, B, f'`` (seven consecutive entries), ``hess_a f =
        A u u^T + B I`` (``A = f'' - f'/n``, ``B = f'/n``).
    terms : tuple of (blocks, x_sign)
        Per term: ``((robot, sign), ...)`` and the sign of ``da/dx`` (0: no x).
    """

    exprs: tuple
    terms: tuple


def third_layout(model) -> ThirdLayout | None:
    """The :class:`ThirdLayout` of a symbolic Model, or None when J has a term that is not a
    radial function ``f(||a||)`` (eq 51's noise terms: the centred form is then not offered)."""
    if model._noise_terms:
        return None
    r = sp.Symbol("r", positive=True)
    exprs, terms = [], []
    for t in model._radials:
        n = sp.sqrt(t.n2)
        f1, f2 = t.f1.subs(n, r), t.f2.subs(n, r)
        if f1.has(n) or f2.has(n) or (f1.free_symbols | f2.free_symbols) - {r}:
            return None
        f3 = sp.diff(f2, r)
        c1 = sp.factor(sp.together(f3 - 3 * f2 / r + 3 * f1 / r**2))
        c2 = sp.factor(sp.together(f2 / r - f1 / r**2))
        a2 = sp.factor(sp.together(f2 - f1 / r))  # hess_a f = a2 u u^T + b2 I
        b2 = sp.factor(sp.together(f1 / r))
        exprs += [c1.subs(r, n), c2.subs(r, n), UnitX(*t.a), UnitY(*t.a), a2.subs(r, n),
                  b2.subs(r, n), t.f1]
        terms.append((tuple(t.blocks), int(t.x_sign)))
    return ThirdLayout(tuple(exprs), tuple(terms))


def _eta_products(eta, n, const):
    """``eta_a eta_b`` enclosed (a <= b)."""
    return {(a, b): const(eta[a]) * eta[b] for a in range(n) for b in range(a, n)}


def _quad(vals, ee, n):
    """``sum_ab X_ab eta_a eta_b`` from an upper triangle ``vals`` and enclosed products."""
    s = 0.0
    for a in range(n):
        for b in range(a, n):
            x = vals.get((a, b))
            if x is None:
                continue
            s = x * (ee[(a, b)] * 2.0 if a != b else ee[(a, b)]) + s
    return s


def _term_derivatives(T, v3, eta, n, const):
    """Per coordinate of z: ``d/dz (sum_terms e^T hess_a f e)`` (q then x), enclosed."""
    out = [0.0] * (n + 2)
    for t, (blocks, xs) in enumerate(T.terms):
        c1, c2, ux, uy = (v3[STRIDE * t + k] for k in range(4))
        e = [0.0, 0.0]
        for k, s in blocks:
            for i in range(2):
                e[i] = const(eta[2 * k + i]) * float(s) + e[i]
        ue = ux * e[0] + uy * e[1]
        ee = e[0] * e[0] + e[1] * e[1]
        cu = c1 * (ue * ue)
        d = (cu * ux + c2 * (e[0] * ue * 2.0 + ee * ux),
             cu * uy + c2 * (e[1] * ue * 2.0 + ee * uy))
        for k, s in blocks:
            for i in range(2):
                out[2 * k + i] = d[i] * float(s) + out[2 * k + i]
        if xs:
            for i in range(2):
                out[n + i] = d[i] * float(xs) + out[n + i]
    return out


def quad_gradient(L: compose.PieceLayout, T: ThirdLayout, v, v3, kappa, eta, const) -> list:
    """``d/dz (eta^T (kappa J^2 hess psi) eta)`` per coordinate of z (q then x), mask 0.

    ``v`` and ``v3`` are the pieces of ``L`` and ``T`` (point values or enclosures on a box);
    see :func:`saddle_mean_value`.
    """
    n = L.n
    ee = _eta_products(eta, n, const)
    J = v[L.J]
    Hee = _quad({k: v[i] for k, i in L.HJ.items()}, ee, n)
    ge = 0.0
    for a in range(n):
        ge = v[L.gJ[a]] * eta[a] + ge
    # per shell k: g_k (nonzero entries), g_k . eta, h_k[eta, eta], h_k eta, 1/beta'_k (^2)
    shells = []
    Lee = 0.0
    for kk in range(len(L.pairs)):
        gk = {c: v[L.gb[(kk, c)]] for c in range(n) if (kk, c) in L.gb}
        if not gk:
            continue
        gke = 0.0
        for c, g in gk.items():
            gke = g * eta[c] + gke
        hk = {(a, c): h for (k2, a, c), h in L.hb.items() if k2 == kk}
        hee = 0.0
        hke = {}
        for (a, c), h in hk.items():
            hee = ee[(min(a, c), max(a, c))] * h + hee
            hke[c] = const(eta[a]) * h + hke.get(c, 0.0)
        ib = 1.0 / v[L.beta[kk]]
        ib2 = ib * ib
        Lee = hee * ib - (gke * gke) * ib2 + Lee
        shells.append((gk, gke, hee, hke, ib, ib2))
    dH = _term_derivatives(T, v3, eta, n, const)
    out = []
    for g in range(n + 2):
        dge, dL = 0.0, 0.0
        if g < n:
            dJ = v[L.gJ[g]]
            for b in range(n):
                dge = v[L.HJ[(min(g, b), max(g, b))]] * eta[b] + dge
            for gk, gke, hee, hke, ib, ib2 in shells:
                if g in gk:
                    dL = ((gke * gke) * gk[g] * (ib2 * ib) * 2.0 - hee * gk[g] * ib2) + dL
                if g in hke:
                    dL = dL - hke[g] * gke * ib2 * 2.0
        else:
            dJ = v[L.gxJ[g - n]]
            for a in range(n):
                if (a, g - n) in L.dgx:
                    dge = v[L.dgx[(a, g - n)]] * eta[a] + dge
        out.append((dJ * Hee + J * dH[g] - ge * dge * 2.0) * kappa - J * dJ * Lee * 2.0
                   - J * J * dL)
    return out


def saddle_mean_value(L: compose.PieceLayout, T: ThirdLayout, v, v3, vc, kappa, eta, dz,
                      const):
    """Centred enclosure of ``eta^T (kappa J^2 hess psi) eta`` on a box (mask 0).

    Parameters
    ----------
    L, T : the piece layouts
    v : list
        The pieces of ``L`` enclosed on the box (hess J, d grad J / dx and grad_x J included).
    v3 : list
        The pieces of ``T`` enclosed on the box.
    vc : list
        The pieces of ``L`` enclosed at the centre c.
    kappa : float
    eta : sequence of float (or arrays of floats, one per box)
    dz : list
        Enclosures of ``z - c`` (q then x).
    const : callable
        ``const(a)``: the exact enclosure of the float(s) ``a``.

    Returns
    -------
    An enclosure of ``Q`` on the box (its upper end < 0 proves claim (c)).
    """
    def sel(k, b):
        return 1.0

    def inv(k, b):
        return 1.0 / b

    ee = _eta_products(eta, L.n, const)
    out = _quad(compose.curvature(L, vc, kappa, sel, inv), ee, L.n)
    for dq, d in zip(quad_gradient(L, T, v, v3, kappa, eta, const), dz, strict=True):
        out = dq * d + out
    return out


def saddle_radial(L: compose.PieceLayout, T: ThirdLayout, v, v3, kappa, eta, const) -> tuple:
    """``(P, S)`` with ``eta^T (kappa J^2 hess psi) eta = P - kappa S^2`` (mask 0).

    ``P = kappa J H[eta, eta] - J^2 L[eta, eta]`` and ``S = grad J . eta``; so ``sup P - kappa
    inf S^2`` bounds the form from above. The square is not expanded into products ``g_a g_b``
    (on a box where grad J changes sign each would be enclosed with both signs), and
    ``H[eta, eta]`` and ``S`` are composed per term of J:
    ``H[eta, eta] = sum_t A_t (u_t . e_t)^2 + B_t |e_t|^2`` and ``S = sum_t f'_t (u_t . e_t)``
    (``e_t = sum_k s_k eta_k``), which keeps the dependency of ``u u^T`` inside each term."""
    n = L.n
    ee = _eta_products(eta, n, const)
    Hee, S = 0.0, 0.0
    for t, (blocks, _) in enumerate(T.terms):
        ux, uy, A, B, f1 = (v3[STRIDE * t + k] for k in range(2, 7))
        e = [0.0, 0.0]
        for k, s in blocks:
            for i in range(2):
                e[i] = const(eta[2 * k + i]) * float(s) + e[i]
        ue = ux * e[0] + uy * e[1]
        Hee = A * (ue * ue) + B * (e[0] * e[0] + e[1] * e[1]) + Hee
        S = f1 * ue + S
    J = v[L.J]
    Lee = _log_beta_form(L, v, eta, ee)
    return (J * Hee) * kappa - (J * J) * Lee, S


def _log_beta_form(L, v, eta, ee):
    """``hess log beta'[eta, eta] = sum_k h_k[eta, eta] / beta'_k - (g_k . eta)^2 / beta'_k^2``."""
    n = L.n
    Lee = 0.0
    for kk in range(len(L.pairs)):
        gke, any_g = 0.0, False
        for c in range(n):
            if (kk, c) in L.gb:
                gke = v[L.gb[(kk, c)]] * eta[c] + gke
                any_g = True
        if not any_g:
            continue
        hee = 0.0
        for (k2, a, c), h in L.hb.items():
            if k2 == kk:
                hee = ee[(min(a, c), max(a, c))] * h + hee
        ib = 1.0 / v[L.beta[kk]]
        Lee = hee * ib - (gke * gke) * (ib * ib) + Lee
    return Lee
