"""Claim (c) at J's cone point, with the tangential critical equation: ``saddle_cone``.

At a robot j near the target, the sensing term ``f(rho_j) = w (rho_j - r_s)^2`` (eq 14, ``rho_j =
||q_j - x||``) is a cone: its curvature along the unit tangent ``t_j = A e_j`` (A the 90-degree
rotation, ``e_j = (q_j - x) / rho_j``, only robot j moves) is ``f'/rho_j = 2 w (1 - r_s/rho_j)``,
which tends to -inf as ``rho_j -> 0``. A fixed direction eta cannot use it (over a box around x,
``e_j`` takes every direction); ``t_j`` turns with the point, which a saddle claim may do (at each
critical point p it names the direction ``t_j(p)`` with ``t_j^T hess psi t_j < 0``).

With ``t = t_j``, ``Q = t^T (kappa J^2 hess psi) t = kappa (J H[t, t] - (g . t)^2) - J^2 L[t, t]``
(``H = hess J``, ``g = grad J``, ``L = hess log beta'``). Every term of J is ``f(||a||)``; robot
j's sensing term has ``u = e_j``, ``u . t = 0``, so it gives ``H[t, t] = c0 + c1 / rho_j`` and no
gradient; robot j's one pair term (robot i, ``a = +-(q_j - q_i)``, ``s = u . (s_j t)``) gives
``A s^2 + B`` and ``g . t = f' s``; each beta' factor k of robot j has a constant isotropic
Hessian ``h_k I`` in j's block (``h_k[t, t] = h_k``) and ``y_k = (grad_j beta'_k . t) /
beta'_k``. For the pair's shell ``k*`` (``grad_j beta'_k* = 2 s_j a``) ``y_k* = 2 r s / b``,
``b = beta'_k*``, unbounded near the shell. So, exactly,

    Q = (kappa J A - kappa f'^2) s^2 + J^2 y_k*^2 + kappa J (c0 + c1/rho_j + B)
        - J^2 sum_k h_k / beta'_k + J^2 sum_{k != k*} y_k^2.

At a critical point the tangential component of ``F = kappa grad J - J grad log beta'`` vanishes:
``kappa f' s - J (2 r s / b + Y) = 0``, ``Y = sum_{k != k*} y_k``, so (``b > 0``, ``f' <= 0``)

    s = Z b,   y_k* = 2 r Z,   Z = J Y / (kappa f' b - 2 J r)   (denominator <= -2 J r < 0),

and Q equals ``E = Z^2 ((kappa J A - kappa f'^2) b^2 + 4 J^2 r^2) + kappa J (c0 + c1/rho_j + B) -
J^2 sum_k h_k / beta'_k + J^2 sum_{k != k*} y_k^2`` there. ``sup E < 0`` on a box B therefore
makes every critical point in B a strict saddle. It is bounded soundly with ``c1 < 0``:
``c0 + c1/rho_j <= c0 + c1/sup rho_j`` (finite even when B holds ``q_j = x``) and, for ``h_k > 0``,
``-h_k/beta'_k <= -h_k/sup beta'_k`` (``beta'_k > 0`` in the region). Without a pair term (one
robot) ``Z`` is absent and ``E = Q``. ``q_j = x`` itself is no critical point (J is not
differentiable there) and never a local minimum: along a unit d in robot j's block with
``d . grad_j (psi - f/J) <= 0`` (the other terms are smooth there), psi falls at the rate
``2 w r_s / J > 0`` (``d/ds f(x + s d) = -2 w r_s`` at s = 0+).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from canav_verify.symbolic.functions import UnitX, UnitY

__all__ = ["R_SYMBOL", "ConeLayout", "ConePlan", "cone_layout", "cone_quad",
           "sensing_coefficients"]

R_SYMBOL = sp.Symbol("r_pair", positive=True)


@dataclass(frozen=True)
class ConePlan:
    """How ``E`` is composed for one robot j (indices into :attr:`ConeLayout.exprs`).

    Attributes
    ----------
    c0, c1 : float
        Robot j's sensing curvature along ``t_j`` is ``c0 + c1 / rho_j`` (exact doubles, c1 < 0).
    rho, e : int, (int, int)
        ``rho_j`` and ``e_j``.
    pair : tuple or None
        ``(r, A, B, f1)`` of robot j's pair term and the index ``k*`` of its shell in
        ``shells``, or None without a pair term.
    shells : tuple of (b, gx, gy, h)
        Per beta' factor of robot j: ``beta'_k``, ``grad_j beta'_k`` and ``h_k``.
    w : tuple of (int, int)
        Per shell ``k != k*`` (in shell order): ``grad_j beta'_k`` at ``q_j = x``, with which
        ``grad_j beta'_k . t = grad_j beta'_k(q_j = x) . t`` exactly (:mod:`.cone_tight`).
    r_fun : int or None
        Index of ``(A(s), f'(s))`` in :attr:`ConeLayout.r_exprs` (functions of the pair's
        distance alone, ``s`` = :data:`R_SYMBOL`), or None.
    b_offset : float or None
        ``beta'_k* = r^2 + b_offset`` (an exact double), or None.
    """

    c0: float
    c1: float
    rho: int
    e: tuple
    pair: tuple | None
    shells: tuple
    w: tuple = ()
    r_fun: int | None = None
    b_offset: float | None = None


@dataclass(frozen=True)
class ConeLayout:
    """The pieces (``exprs``, J first), one :class:`ConePlan` per robot (None: not offered) and
    the pair terms' ``(A, f')`` as functions of ``r`` alone (``r_exprs``, in :data:`R_SYMBOL`)."""

    exprs: tuple
    plans: tuple
    n_robots: int
    r_exprs: tuple = ()


def _exact(c) -> float | None:
    c = sp.nsimplify(c) if not c.is_Rational else c
    if not c.is_Rational or sp.Rational(float(c)) != c:
        return None
    return float(c)


def sensing_coefficients(model, j: int) -> tuple | None:
    """``(c0, c1)`` with robot j's sensing term ``f`` having ``f'(r) / r = c0 + c1 / r`` (exact
    doubles, ``c1 < 0``), or None when robot j has no such single sensing term."""
    qj = model.robot(j)
    own = (qj[0] - model.x[0], qj[1] - model.x[1])
    sense = [t for t in model._radials if t.x_sign == -1 and tuple(t.a) == own
             and len(t.blocks) == 1]
    if len(sense) != 1:
        return None
    r = sp.Symbol("r", positive=True)
    f1 = sp.expand(sense[0].f1.subs(sp.sqrt(sense[0].n2), r))
    c0, c1 = sp.diff(f1, r), f1.subs(r, 0)
    if sp.expand(f1 - c0 * r - c1) != 0 or not (c0.is_number and c1.is_number):
        return None
    c0, c1 = _exact(c0), _exact(c1)
    if c0 is None or c1 is None or not c1 < 0:
        return None
    return c0, c1


def _plan(model, j: int, put, put_r) -> ConePlan | None:
    r = sp.Symbol("r", positive=True)
    qj = model.robot(j)
    own = (qj[0] - model.x[0], qj[1] - model.x[1])
    sense, pairs = [], []
    for t in model._radials:
        if not any(k == j for k, _ in t.blocks):
            continue
        if tuple(t.a) == own and t.x_sign == -1 and len(t.blocks) == 1:
            sense.append(t)
        elif t.x_sign == 0 and len(t.blocks) == 2:
            pairs.append(t)
        else:
            return None
    coef = sensing_coefficients(model, j)
    if len(sense) != 1 or len(pairs) > 1 or coef is None:
        return None
    c0, c1 = coef
    rho = put(sp.sqrt(sense[0].n2))
    e = (put(UnitX(*own)), put(UnitY(*own)))
    shells, star, at_x = [], None, []
    a_pair = None
    if pairs:
        t = pairs[0]
        sj = dict(t.blocks)[j]
        a_pair = (sj * t.a[0], sj * t.a[1])  # = q_j - q_i
    for kk, key in enumerate(model.pair_keys):
        if j not in key:
            continue
        g = model.grad_beta_terms[key]
        gx, gy = g[2 * j], g[2 * j + 1]
        hxx, hyy = sp.diff(gx, model.q[2 * j]), sp.diff(gy, model.q[2 * j + 1])
        hxy = sp.diff(gx, model.q[2 * j + 1])
        if not (hxx.is_number and hxx == hyy and hxy == 0) or _exact(hxx) is None:
            return None
        if (a_pair is not None and key[1] < model.N
                and sp.expand(gx - 2 * a_pair[0]) == 0 and sp.expand(gy - 2 * a_pair[1]) == 0):
            star = len(shells)
        shells.append((put(model.beta_terms[key]), put(gx), put(gy), _exact(hxx)))
        at_x.append((gx.subs({model.q[2 * j]: model.x[0], model.q[2 * j + 1]: model.x[1]}),
                     gy.subs({model.q[2 * j]: model.x[0], model.q[2 * j + 1]: model.x[1]})))
        del kk
    pair = None
    if pairs:
        if star is None:
            return None
        t = pairs[0]
        nn = sp.sqrt(t.n2)
        f1p, f2p = t.f1.subs(nn, r), t.f2.subs(nn, r)
        if f1p.has(nn) or (f1p.free_symbols | f2p.free_symbols) - {r}:
            return None
        Ar = sp.factor(sp.together(f2p - f1p / r))
        A = Ar.subs(r, nn)
        B = sp.factor(sp.together(f1p / r)).subs(r, nn)
        pair = ((put(nn), put(A), put(B), put(t.f1)), star)
        boff = sp.expand(model.beta_terms[model.pair_keys[_shell_key(model, j, star)]] - t.n2)
        if boff.is_number and _exact(boff) is not None:
            w = tuple((put(gx), put(gy)) for k, (gx, gy) in enumerate(at_x) if k != star)
            r_fun = put_r((Ar.subs(r, R_SYMBOL), f1p.subs(r, R_SYMBOL)))
            return ConePlan(c0, c1, rho, e, pair, tuple(shells), w, r_fun, _exact(boff))
    return ConePlan(c0, c1, rho, e, pair, tuple(shells))


def _shell_key(model, j: int, k: int) -> int:
    """Index in ``model.pair_keys`` of robot j's k-th shell."""
    return [i for i, key in enumerate(model.pair_keys) if j in key][k]


def cone_layout(model) -> ConeLayout | None:
    """The :class:`ConeLayout` of a symbolic Model, or None when no robot has a plan (eq 51's
    noise terms, or every robot in more than one pair term: only one pair's shell can be
    substituted from the one tangential equation)."""
    if model._noise_terms:
        return None
    exprs, r_exprs = [model.J], []

    def put(e):
        exprs.append(e)
        return len(exprs) - 1

    def put_r(pair):
        r_exprs.extend(pair)
        return len(r_exprs) - 2

    plans = tuple(_plan(model, j, put, put_r) for j in range(model.N))
    if all(p is None for p in plans):
        return None
    return ConeLayout(tuple(exprs), plans, model.N, tuple(r_exprs))


def cone_quad(T: ConeLayout, j: int, v, kappa, const, top):
    """``E`` for robot j (see the module docstring), composed in any arithmetic.

    ``v`` holds the pieces of ``T`` (point values or enclosures on a box), ``const(a)`` encloses
    the float ``a`` exactly and ``top(y)`` the upper end of the enclosure y (a point value, itself
    for floats). Returns an enclosure of ``E`` on the box's part of the region (its upper end
    < 0 proves the claim), or None when robot j has no plan.
    """
    plan = T.plans[j]
    if plan is None:
        return None
    J = v[0]
    ex, ey = v[plan.e[0]], v[plan.e[1]]
    star = plan.pair[1] if plan.pair is not None else None
    Y, ysq, sh = 0.0, 0.0, 0.0
    for k, (b, gx, gy, h) in enumerate(plan.shells):
        bk = v[b]
        # -h/beta' <= -h/sup beta' where h > 0 (beta' > 0 in the region)
        sh = (const(h) / top(bk) if h > 0 else const(h) / bk) + sh
        if k == star:
            continue
        y = (v[gy] * ex - v[gx] * ey) / bk  # grad_j beta'_k . t / beta'_k, t = (-e_y, e_x)
        Y = y + Y
        ysq = y * y + ysq
    JJ = J * J
    Bs = const(plan.c0) + const(plan.c1) / top(v[plan.rho])
    if plan.pair is None:
        return J * Bs * kappa - JJ * sh + JJ * ysq
    (r, A, B, f1), _ = plan.pair
    b = v[plan.shells[star][0]]
    rr, AA, BB, ff = v[r], v[A], v[B], v[f1]
    Z = (J * Y) / (ff * b * kappa - J * rr * 2.0)
    c2 = (J * AA - ff * ff) * (b * b) * kappa + JJ * (rr * rr) * 4.0
    return (Z * Z) * c2 + J * (Bs + BB) * kappa - JJ * sh + JJ * ysq
