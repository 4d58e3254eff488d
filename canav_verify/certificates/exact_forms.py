"""Proved closed forms of quantities on their regions, added as equivalent forms (issue 16).

An interval enclosure of ``||grad_q J||`` or of eq 18's ``h`` on a box that straddles the
region's boundary reaches far below the true infimum: the boxes next to ``J = delta`` (eq 22) or
``||q_i - q_j|| = d_ij - delta`` (Lemma 1's ``D(q)``) are never decided, so the sound side
converges only as fast as a 3-dimensional boundary can be tiled. Where the quantity has an exact
structure, a second form that is equal to it *on the region* encloses the infimum at once:

* one robot (``N = 1``, the packet-dropping ``J`` of eq 14): ``J = (||q - x|| - r_s)^2`` and
  ``||grad_q J||^2 = 4 (||q - x|| - r_s)^2 = 4 J`` exactly (the model writes the direction as a
  unit vector with ``|u|^2 = 1``, so ``q = x`` costs nothing). On ``F3`` the point is outside
  ``F_d = {0 <= J < delta}`` (eq 22, no robot pairs) and ``J >= 0``, hence ``J >= delta`` and
  ``||grad_q J|| = 2 sqrt(Max(J, delta))``, whose enclosure is ``>= 2 sqrt(delta)`` on every box;
* one robot and no obstacle: ``beta' = (R' - r)^2 - ||q||^2`` is the boundary term alone, so
  ``||grad beta'|| / beta' = 2 ||q|| / beta' = 2 sqrt((R' - r)^2 - beta') / beta'``, decreasing
  in ``beta'``; on F3 ``beta' >= epsilon``, so it equals the same with ``Max(beta', epsilon)``,
  whose enclosure is ``<= 2 sqrt((R' - r)^2 - epsilon) / epsilon`` on every box;
* the same world, eq 32's ratio: with ``||grad J|| = 2 sqrt(J)`` (the floor ``Max(., floor)``
  is inactive on F3, where ``||grad J|| >= floor`` is proved by ``inf_grad_J``) it is
  ``sqrt(J) sqrt((R' - r)^2 - beta') / beta'`` on F3, written with ``Max(J, delta)`` and
  ``Max(beta', epsilon)``;
* one robot, the moving target's ``V0 = (grad_x J)^T Phi x / Max(||grad_q J||, floor)``: ``J``
  depends on ``q - x`` only, so ``grad_x J = -grad_q J``, and Cauchy-Schwarz gives ``|V0| <=
  ||Phi x||`` (``||grad_q J||`` is the model's norm, that of ``grad_q J`` with ``|u| = 1``), so
  ``V0 = Min(||Phi x||, V0)`` everywhere; the enclosure of the Min is at most the target's speed
  ``||Phi x||`` on every box, whatever the direction of ``q - x``;
* three robots: eq 18 per robot as ``Max(0, A_i, B_i)`` (:func:`h_form_three_robots`), which is
  never below 0;
* two robots (``N = 2``): eq 18 sums one pair term per robot, ``h = 2 Max(0, d - r)^4`` with
  ``r = ||q_0 - q_1||`` (active pairs; as printed the weight is ``Heaviside(d - delta - r, 1)``,
  which is 1 on the region). Lemma 1's region asks ``r <= d - delta``, so
  ``h = 2 Max(d - r, delta)^4 >= 2 delta^4`` there; ``r = 0`` is harmless for the same reason.

Each identity is proved here by SymPy on the model's own expressions (an expanded difference that
is exactly zero) before the form is added; a model where the proof fails (for example eq 51's
noise terms in ``J``) keeps its original form only. The forms reach the engine and the checker
through the condition's quantity (``conditions.quantities``): the checker replays a leaf with
whichever form proves it, exactly as for the other equivalent forms. The first form stays the
original expression, which is what the witness side is evaluated with.
"""

from __future__ import annotations

import dataclasses

import sympy as sp

from canav_verify.symbolic.functions import UnitX, UnitY

__all__ = ["SOURCES", "grad_J_form_one_robot", "grad_beta_form_boundary_only",
           "h_form_three_robots", "h_form_two_robots", "ratio_form_boundary_only",
           "speed_cap_one_robot",
           "with_exact_forms"]

SOURCES = {
    "inf_grad_J": "exact form: ||grad J|| = 2 sqrt(Max(J, delta)) on F3 (N = 1, J >= delta)",
    "sup_grad_beta_over_beta": "exact form: ||grad beta'||/beta' = 2 sqrt((R' - r)^2 - beta') / "
                               "beta' on F3 (one robot, no obstacle, beta' >= epsilon)",
    "sup_ratio_eq32": "exact form: J ||grad beta'|| / (||grad J|| beta') = sqrt(J) sqrt((R' - "
                      "r)^2 - beta') / beta' on F3 (one robot, no obstacle)",
    "inf_h_printed": "exact form: h = 2 Max(d - r, delta)^4 on E & D(q) != {} (N = 2), or "
                     "sum_i Max(0, A_i, B_i) per robot (N = 3, never below 0)",
    "inf_h_active": "exact form: h = 2 Max(d - r, delta)^4 on E & D(q) != {} (N = 2), or "
                    "sum_i Max(0, A_i, B_i) per robot (N = 3, never below 0)",
    "inf_eps_ij": "exact form: -Gamma / |Xi| = -X / |Z| with Gamma = J bar-beta X, Xi = J "
                  "bar-beta Z (N = 1: J >= delta, bar-beta > 0 in F'; conditions.lemma5)",
    "sup_moving_target_V0": "exact form: V0 = Min(||Phi x||, V0) (N = 1: grad_x J = -grad_q J, "
                            "Cauchy-Schwarz)",
}
"""What the added form is, by quantity (recorded as the bracket's sound-side source)."""


def _zero(e) -> bool:
    return sp.expand(e) == 0


def grad_J_form_one_robot(model, delta):
    """``2 sqrt(Max(J, delta))``, equal to ``||grad_q J||`` on F3 for one robot, or None.

    None unless ``N = 1``, ``||grad_q J||^2 - 4 J`` expands to exactly 0 and ``J`` is proved
    non-negative (SymPy's assumptions on the real symbols).
    """
    if model.N != 1:
        return None
    J = model.J
    if not _zero(model.grad_q_J_norm2_engine - 4 * J) or not J.is_nonnegative:
        return None
    return 2 * sp.sqrt(sp.Max(J, delta))


def grad_beta_form_boundary_only(model, expr, epsilon):
    """``2 sqrt(Max((R' - r)^2 - B, 0)) / B`` with ``B = Max(beta', epsilon)``, equal to the
    clamped ``||grad beta'|| / beta'`` (``expr``, :func:`~.conditions.lemma4.on_F3`) on F3 when
    ``beta'`` is the boundary term alone, or None.

    The identity is proved on the region, where ``Max(beta', epsilon) = beta'``: both sides with
    that substitution, squared, cancel to exactly 0.
    """
    if model.N != 1 or len(model.beta_terms) != 1:
        return None
    (key, b), = model.beta_terms.items()
    if key[1] != model.spec.boundary_index:
        return None
    top = (model.spec.R - model.spec.robot_radii[0]) ** 2
    B = sp.Max(b, epsilon)
    form = 2 * sp.sqrt(sp.Max(top - B, 0)) / B
    on_region = {B: b, sp.Max(epsilon, b): b}
    lhs, rhs = expr.xreplace(on_region), (2 * sp.sqrt(top - b) / b)
    if lhs.atoms(sp.Max) or sp.cancel(sp.together(lhs**2 - rhs**2)) != 0:
        return None
    return form


def ratio_form_boundary_only(model, expr, delta, epsilon, floor):
    """``sqrt(Max(J, delta)) sqrt(Max((R' - r)^2 - B, 0)) / B``, ``B = Max(beta', epsilon)``,
    equal to eq 32's ratio ``expr`` (clamped and floored, :mod:`.conditions.lemma4`) on F3 for
    one robot without obstacles, or None.

    On F3: ``Max(beta', epsilon) = beta'``, ``Max(||grad J||, floor) = ||grad J||`` (the floor is
    inf_grad_J's proved sound side) and ``||grad J||^2 = 4 J``; the squared difference then
    cancels to exactly 0.
    """
    if grad_J_form_one_robot(model, delta) is None or len(model.beta_terms) != 1:
        return None
    (key, b), = model.beta_terms.items()
    if key[1] != model.spec.boundary_index:
        return None
    top = (model.spec.R - model.spec.robot_radii[0]) ** 2
    J = model.J
    g = sp.sqrt(model.grad_q_J_norm2_engine)
    on_region = {sp.Max(b, epsilon): b}
    if floor is not None and floor > 0:
        on_region[sp.Max(g, sp.Rational(floor))] = g
    lhs = expr.xreplace(on_region)
    rhs = J * sp.sqrt(top - b) / (b * sp.sqrt(J))
    if lhs.atoms(sp.Max) or sp.cancel(sp.together(
            (lhs**2 - rhs**2).xreplace({model.grad_q_J_norm2_engine: 4 * J}))) != 0:
        return None
    B = sp.Max(b, epsilon)
    return sp.sqrt(sp.Max(J, delta)) * sp.sqrt(sp.Max(top - B, 0)) / B


def speed_cap_one_robot(model, phi_x):
    """``||Phi x|| = sqrt(P_0^2 + P_1^2)`` (``phi_x = (P_0, P_1)``), which bounds ``|V0|`` for one
    robot (see the module), or None.

    Proved by SymPy: ``grad_x J + grad_q J`` expands to 0; with the unit vector ``(UnitX,
    UnitY) = (c, s)``, ``G_0^2 + G_1^2 - ||grad_q J||^2`` (the model's norm) is a multiple of
    ``c^2 + s^2 - 1``; and Lagrange's identity ``|G|^2 |P|^2 - (G . P)^2 = (G_0 P_1 - G_1
    P_0)^2`` expands to 0. Hence ``|(grad_x J) . P| <= ||grad_q J|| ||P||`` wherever ``|u| = 1``
    (at ``q = x`` the model's unit vector is 0 and ``grad_x J . P = 0``).
    """
    if model.N != 1:
        return None
    G, Gx = model.grad_q_J_engine, model.grad_x_J_engine
    if not all(_zero(a + b) for a, b in zip(G, Gx, strict=True)):
        return None
    units = {e for g in G for e in g.atoms(UnitX, UnitY)}
    if len({e.args for e in units}) > 1:
        return None
    c, s = sp.Dummy("c", real=True), sp.Dummy("s", real=True)
    plain = [g.xreplace({e: c if isinstance(e, UnitX) else s for e in units}) for g in G]
    diff = sp.expand(plain[0] ** 2 + plain[1] ** 2 - model.grad_q_J_norm2_engine)
    if sp.rem(sp.Poly(diff, c), sp.Poly(c**2 + s**2 - 1, c)).as_expr().expand() != 0:
        return None
    g0, g1, p0, p1 = sp.symbols("g0 g1 p0 p1", real=True)
    if not _zero((g0**2 + g1**2) * (p0**2 + p1**2) - (g0 * p0 + g1 * p1) ** 2
                 - (g0 * p1 - g1 * p0) ** 2):
        return None
    return sp.sqrt(phi_x[0] ** 2 + phi_x[1] ** 2)


def h_form_two_robots(model, h, delta, *, printed: bool):
    """``2 Max(d - r, delta)^4``, equal to ``h`` on Lemma 1's region for two robots, or None.

    ``h`` is eq 18's expression over every active pair (``printed=False``) or as printed, with
    the weight ``Heaviside(d - delta - r, 1)`` (``printed=True``), which is 1 where
    ``r <= d - delta``. None unless ``N = 2`` and the identity expands to exactly 0.
    """
    if model.N != 2:
        return None
    (i, j), = model.robot_pairs
    a, b = model.robot(i), model.robot(j)
    r = sp.sqrt((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2)
    d = model.spec.d[(i, j)]
    if printed:
        on_region = h.replace(lambda e: isinstance(e, sp.Heaviside), lambda e: sp.Integer(1))
        ok = _zero(on_region - 2 * (d - r) ** 4)
    else:
        ok = _zero(h - 2 * sp.Max(0, d - r) ** 4)
    return 2 * sp.Max(d - r, delta) ** 4 if ok else None


def h_form_three_robots(model, h, delta, *, printed: bool):
    """``sum_i Max(0, A_i, B_i)``, equal to eq 18's ``h`` for three robots, or None.

    Each robot ``i`` has two pair terms ``c_1 u_1 + c_2 u_2`` (``u`` the unit vectors of eq 18,
    ``c`` the signed weights), so ``h_i = c_1^2 + c_2^2 + 2 c_1 c_2 cos`` with ``cos = u_1 .
    u_2``, and ``h_i = A_i = B_i`` with ``A_i = (c_1 - c_2)^2 + 2 c_1 c_2 Max(0, 1 + cos)``,
    ``B_i = (c_1 + c_2)^2 - 2 c_1 c_2 Max(0, 1 - cos)``: the Max are inactive because ``|cos|
    <= 1`` (Lagrange's identity ``|u|^2 |w|^2 - (u . w)^2 = (u_x w_y - u_y w_x)^2``, expanded to
    0 here), and ``h_i >= 0`` (a squared norm). The enclosure of ``Max(0, A_i, B_i)`` is never
    below 0, where the expanded ``h`` reaches -2.4e4 on ref-three-robots. Proved: the sum of
    the ``c_1^2 + c_2^2 + 2 c_1 c_2 cos`` expands to ``h`` exactly.
    """
    if model.N != 3:
        return None
    delta = sp.sympify(delta)
    total, form = sp.Integer(0), sp.Integer(0)
    for i in range(model.N):
        terms = []
        for key, t in model._pair_terms.items():
            if i in key:
                r, d = sp.sqrt(t.n2), model.spec.d[key]
                w = (sp.Heaviside(d - delta - r, 1) * (d - r) ** 2 if printed
                     else sp.Max(0, d - r) ** 2)
                terms.append(((1 if key[0] == i else -1) * w, t.unit_engine))
        if len(terms) != 2:
            return None
        (c1, u), (c2, v) = terms
        cos = u[0] * v[0] + u[1] * v[1]
        total += c1**2 + c2**2 + 2 * c1 * c2 * cos
        form += sp.Max(0, (c1 - c2) ** 2 + 2 * c1 * c2 * sp.Max(0, 1 + cos),
                       (c1 + c2) ** 2 - 2 * c1 * c2 * sp.Max(0, 1 - cos))
    a, b, c, e = sp.symbols("a b c e", real=True)
    if not (_zero(total - h) and _zero((a**2 + b**2) * (c**2 + e**2) - (a * c + b * e) ** 2
                                       - (a * e - b * c) ** 2)):
        return None
    return form


def with_exact_forms(prepared, quantity, *, delta, epsilon):
    """``quantity`` with its proved exact form appended (a tuple of forms), or unchanged.

    Parameters
    ----------
    prepared : canav_verify.pipeline.Prepared
    quantity : canav_verify.certificates.conditions.Quantity
    delta, epsilon : exact numbers
        The regions' parameters (eqs 21-26).
    """
    m = prepared.model
    name, expr = quantity.name, quantity.expr
    if callable(expr) and name == "sup_ratio_eq32" \
            and ratio_form_boundary_only(m, expr(None), delta, epsilon, None) is not None:
        def both(floor, _expr=expr):
            form = ratio_form_boundary_only(m, _expr(floor), delta, epsilon, floor)
            return _expr(floor) if form is None else (_expr(floor), form)
        return dataclasses.replace(quantity, expr=both)
    if callable(expr) or isinstance(expr, tuple | list):
        return quantity
    if name == "inf_grad_J" and quantity.region.name == "F3(delta, epsilon)":
        form = grad_J_form_one_robot(m, delta)
    elif name == "sup_grad_beta_over_beta" and quantity.region.name == "F3(delta, epsilon)":
        form = grad_beta_form_boundary_only(m, expr, epsilon)
    elif name in ("inf_h_printed", "inf_h_active") and quantity.region.name == "E & D(q) != {}":
        form = h_form_two_robots(m, expr, delta, printed=name == "inf_h_printed") or \
            h_form_three_robots(m, expr, delta, printed=name == "inf_h_printed")
    else:
        form = None
    if form is None:
        return quantity
    return dataclasses.replace(quantity, expr=(expr, form))
