"""The lemmas' quantities: which expression is bounded, over which region, in which direction.

Canonical names (DESIGN 3.4): ``inf_h_printed``, ``inf_h_active``, ``sup_J``, ``inf_grad_J``,
``sup_grad_beta_over_beta``, ``sup_ratio_eq32``, ``inf_beta_grad_J``, ``sup_beta``,
``sup_beta_grad_x_J_norm_x``. Every expression comes from the SymPy model; the regions are the
paper's, exactly as printed, with ``x`` over the target-region disc.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

__all__ = ["QuantitySpec", "e_region", "eps_s_of", "f3_region", "lemma1_region",
           "lemma5_quantities", "paper_quantities"]


@dataclass(frozen=True)
class QuantitySpec:
    """One bounded quantity.

    Attributes
    ----------
    name : str
        Canonical name.
    kind : {"sup", "inf"}
    region : Region
    expr : sympy.Expr or callable
        The bounded expression, or ``floor -> expr`` for quantities that use the proved
        ``inf ||grad J||`` (its sound lower side) as a floor of ``||grad J||``.
    weight : float
        Share of the time budget.
    description : str
        What it is, with the paper's equation numbers.
    """

    name: str
    kind: str
    region: object
    expr: object
    weight: float
    description: str

    def expression(self, grad_floor=None):
        """The SymPy expression (with the ``||grad J||`` floor where it applies)."""
        return self.expr(grad_floor) if callable(self.expr) else self.expr

    @property
    def uses_floor(self) -> bool:
        return callable(self.expr)


def _target(prepared):
    from canav_verify.bounds.paper_regions import Target

    reg = prepared.workspace.target.region
    c = prepared.to_centred(reg.center)
    return Target((float(c[0]), float(c[1])), float(reg.radius))


def lemma1_region(prepared, delta):
    """E with D(q) non-empty (Lemma 1), over q only (h does not depend on x)."""
    from canav_verify.bounds.paper_regions import region_lemma1

    return region_lemma1(prepared.model, delta)


def f3_region(prepared, delta, eps):
    """F3(delta, epsilon) of eq 26, with x over the target region.

    Written in the reduced form (``bounds.paper_regions``): outside F_d every B'_ij(eps) is
    removed, so on F3 every beta'_ij >= eps, and F_d (eq 22) itself is removed.
    """
    from canav_verify.bounds.paper_regions import region_F3

    return region_F3(prepared.model, delta, eps, _target(prepared), form="reduced")


def e_region(prepared):
    """E (Lemma 1: every q_j in the workspace disc) with x over the target region."""
    from canav_verify.bounds.paper_regions import region_E

    return region_E(prepared.model, target=_target(prepared))


def paper_quantities(prepared, *, delta, epsilon) -> list[QuantitySpec]:
    """Every quantity of Lemmas 1, 4 and 6 for a prepared workspace."""
    m = prepared.model
    out = []
    if m.N >= 2:
        L1 = lemma1_region(prepared, delta)
        out += [
            QuantitySpec("inf_h_printed", "inf", L1, m.h_printed(delta), 1.0,
                         "eq 18 as printed: pairs in D(q) only"),
            QuantitySpec("inf_h_active", "inf", L1, m.h_active, 1.0,
                         "eq 18 over every pair closer than d_ij (what B of eq 16 sums)"),
        ]
    F3 = f3_region(prepared, delta, epsilon)
    # On F3 every beta'_ij >= eps, so beta'_ij may be replaced by Max(beta'_ij, eps) without
    # changing any value on the region; the enclosures of boxes that straddle the region's
    # boundary then stay finite (a division by an enclosure of beta'_ij that reaches 0 would
    # give the whole line).
    clamp = {b: sp.Max(b, epsilon) for b in m.beta_terms.values()}

    def on_F3(e):
        return e.xreplace(clamp)

    grad_norm = sp.sqrt(m.grad_q_J_norm2_engine)
    gx_norm = sp.sqrt(m.grad_x_J_norm2_engine)
    off = prepared.dynamics_offset
    xx, xy = m.x
    x_norm = sp.sqrt((xx + sp.Rational(repr(float(off[0])))) ** 2
                     + (xy + sp.Rational(repr(float(off[1])))) ** 2)

    def floored(floor):
        # On F3, ||grad J|| >= floor once inf_grad_J's sound side proved it (its proof tree is
        # replayed with the certificate), so Max(||grad J||, floor) has the same values there.
        return grad_norm if floor is None or floor <= 0 else sp.Max(grad_norm, sp.Rational(floor))

    out += [
        # eq 17: ||A||^2 = sum_j 4 (||q_j - x|| - r_s)^2, A the sensing part of grad J (eq 16)
        QuantitySpec("sup_A_norm2", "sup", e_region(prepared), 4 * m.sensing, 0.5,
                     "Lemma 1, eq 17: sup ||A||^2 over E, x in the target region"),
        QuantitySpec("sup_J", "sup", F3, m.J, 1.0, "Lemma 4, eq 33: sup J over F3"),
        QuantitySpec("inf_grad_J", "inf", F3, grad_norm, 2.0,
                     "Lemma 4, eq 33: inf ||grad_q J|| over F3"),
        QuantitySpec("sup_grad_beta_over_beta", "sup", F3, on_F3(m.grad_beta_norm_over_beta), 1.0,
                     "Lemma 4, eqs 33-34: sup ||grad_q beta'|| / beta' over F3"),
        QuantitySpec("sup_ratio_eq32", "sup", F3,
                     lambda fl: on_F3(m.J * m.grad_beta_norm_over_beta) / floored(fl), 2.0,
                     "Lemma 4, eq 32: sup J ||grad beta'|| / (||grad J|| beta') over F3"),
        QuantitySpec("inf_beta_grad_J", "inf", F3, lambda fl: on_F3(m.beta) * floored(fl), 1.0,
                     "Lemma 6, eq 49: inf beta' ||grad_q J|| over F3"),
        QuantitySpec("sup_beta", "sup", F3, on_F3(m.beta), 1.0,
                     "Lemma 6, eq 49: sup beta' over F3"),
        QuantitySpec("sup_beta_grad_x_J_norm_x", "sup", F3, on_F3(m.beta) * gx_norm * x_norm, 1.0,
                     "Lemma 6, eq 49: sup beta' ||grad_x J|| ||x|| over F3 (x in the frame of "
                     "eq 3)"),
    ]
    return out + lemma5_quantities(prepared, delta=delta)


def eps_s_of(prepared) -> tuple[float, float]:
    """Lemma 5's ``eps_s`` (closed form over the target-region disc): an outward bracket."""
    from canav_verify.certificates import formulas as F

    m = prepared.model
    reg = prepared.workspace.target.region
    tc = prepared.to_centred(reg.center)
    obstacles = [(float(o[0]), float(o[1]), float(o[2])) for o in m.spec.obstacles]
    return F.eps_s_bracket(obstacles=obstacles, robot_radii=[float(r) for r in
                           m.spec.robot_radii], r_s=float(m.spec.r_s),
                           region_center=(float(tc[0]), float(tc[1])),
                           region_radius=reg.radius)


def lemma5_quantities(prepared, *, delta) -> list[QuantitySpec]:
    """Lemma 5's ``eps_ij`` (eq 42), bounded from below by ``inf -Gamma / |Xi|``.

    One quantity ``inf_eps_ij:robot<i>-obstacle<o>`` per robot and obstacle (real or virtual),
    over ``B'_ij(eps_s) - F_d(delta)`` within ``F'`` (the lemma is about critical points in
    ``F0 ⊆ F'``; outside ``F'`` another ``beta'`` is negative and the signs of ``bar-beta'``,
    ``Gamma`` and ``Xi`` flip), with x over the target region. The paper defines
    ``eps_ij = inf |Gamma| / |Xi|`` and argues separately (eqs 43-44, under its assumptions) that
    ``Gamma < 0``; ``-Gamma / |Xi| <= |Gamma| / |Xi|`` needs neither: ``epsilon < inf -Gamma /
    |Xi|`` gives ``Gamma + beta'_ij Xi < 0`` at every critical point of phi in ``F0`` directly
    (``beta'_ij < epsilon`` there, eq 41). ``Xi`` is the corrected form
    (``Model.Xi(as_printed=False)``: eq 39 drops a term, see the derivation), with the
    workspace's kappa. The shell uses the upper end of ``eps_s``'s bracket, a superset of the
    printed region, so the sound (lower) side is a sound lower bound of the printed ``eps_ij``;
    the witness side is not used for a verdict. Empty when there are no obstacles or
    ``eps_s <= 0`` (the lemma's assumption fails).
    """
    from canav_verify.bounds.paper_regions import cond_B_prime, cond_F, cond_F_d

    m = prepared.model
    M = m.spec.n_obstacles
    eps_lo, eps_hi = eps_s_of(prepared)
    if M == 0 or not eps_hi > 0:
        return []
    kappa = sp.Rational(repr(float(prepared.workspace.navigation.kappa)))
    eps = sp.Rational(repr(float(eps_hi)))
    target = _target(prepared)
    out = []
    from canav_verify.bounds.paper_regions import _region

    for i in range(m.N):
        for o in range(M):
            j = m.N + o
            gamma = m.Gamma(i, j)
            xi = m.Xi(i, j, as_printed=False).xreplace({m.kappa: kappa})
            cond = sp.And(cond_F(m), cond_B_prime(m, (i, j), eps), sp.Not(cond_F_d(m, delta)))
            region = _region(m, target, cond, f"F' & B'[robot{i}-obstacle{o}](eps_s) - F_d",
                             "Lemma 5: B'_ij(eps_s) - F_d(delta) within F', x in the target "
                             "region", needs_x=True)
            # hook (issue 17, helper "noise"): SymPy's Abs(...) evaluation of eq 51's Xi runs
            # signsimp over every chord Max (about 50 s per pair); keep it unevaluated there
            abs_xi = sp.Abs(xi, evaluate=m.spec.receiver != "communication-noise")
            out.append(QuantitySpec(
                f"inf_eps_ij:robot{i}-obstacle{o}", "inf", region,
                -gamma / abs_xi, 1.0,
                f"Lemma 5, eq 42: inf -Gamma / |Xi| over B'_ij(eps_s) - F_d(delta) for robot {i} "
                f"and obstacle {o} (Xi with the term eq 39 drops; a lower bound of eps_ij)"))
    return out
