"""Lemma 5 (eqs 41-44): ``epsilon < eps_1 = min(min_ij eps_ij, eps_s)``.

``eps_s`` is a closed form over the target-region disc; each ``eps_ij`` (eq 42) is bounded from
below by ``inf -Gamma / |Xi|`` over ``F' & B'_ij(eps_s) - F_d(delta)``, one quantity
``inf_eps_ij:robot<i>-obstacle<o>`` per robot and obstacle (real or virtual).
"""

from __future__ import annotations

import math

import sympy as sp

from canav_verify.certificates import arb_formulas as A
from canav_verify.certificates import formulas as F
from canav_verify.certificates.conditions import noise_goal
from canav_verify.certificates.conditions._base import (
    Advice,
    Check,
    Context,
    Derived,
    Quantity,
    RegionRef,
    derived,
    echo,
    num,
    pair,
    unnum,
)
from canav_verify.certificates.schema import FindingModel, Lemma5Model
from canav_verify.certificates.verdicts import FAILS, HOLDS, INCONCLUSIVE, decide
from canav_verify.symbolic.functions import UnitX, UnitY

KEY = "lemma5"
TITLE = "Lemma 5 (eqs 41-44)"
MODEL = Lemma5Model
PREFIX = "inf_eps_ij:"


def eps_ij_region(i: int, o: int) -> RegionRef:
    """``F' & B'_ij(eps_s) - F_d`` for robot ``i`` and obstacle ``o``."""
    return RegionRef(f"F' & B'[robot{i}-obstacle{o}](eps_s) - F_d")


def _geometry(prepared):
    m = prepared.model
    reg = prepared.workspace.target.region
    tc = prepared.to_centred(reg.center)
    obstacles = [(float(o[0]), float(o[1]), float(o[2])) for o in m.spec.obstacles]
    return dict(obstacles=obstacles, robot_radii=[float(r) for r in m.spec.robot_radii],
                r_s=float(m.spec.r_s), region_center=(float(tc[0]), float(tc[1])),
                region_radius=reg.radius)


def eps_s_of(prepared) -> tuple[float, float]:
    """Lemma 5's ``eps_s`` (closed form over the target-region disc): an outward bracket."""
    return F.eps_s_bracket(**_geometry(prepared))


def quantities(prepared, *, delta, epsilon) -> list[Quantity]:
    """``inf -Gamma / |Xi|`` (eq 42) per robot and obstacle.

    Over ``B'_ij(eps_s) - F_d(delta)`` within ``F'`` (the lemma is about critical points in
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
    ``eps_s <= 0`` (the lemma's assumption fails), and for eq 51 where the lemma does not apply
    (issue 17: J is not C^1, hess J has Dirac masses; building these Hessians takes a minute).
    """
    if noise_goal.override(KEY, prepared) is not None:  # issue 17 (helper "noise")
        return []
    m = prepared.model
    M = m.spec.n_obstacles
    _, eps_hi = eps_s_of(prepared)
    if M == 0 or not eps_hi > 0:
        return []
    kappa = sp.Rational(repr(float(prepared.workspace.navigation.kappa)))
    out = []
    for i in range(m.N):
        for o in range(M):
            j = m.N + o
            xi = m.Xi(i, j, as_printed=False).xreplace({m.kappa: kappa})
            # fastcheck: Abs unevaluated (its sign simplification costs ~6 s per pair and
            # returns the same tree, checked on ref-two-robots-one-obstacle and paper-fig3)
            expr = -m.Gamma(i, j) / sp.Abs(xi, evaluate=False)
            form = one_robot_form(m, i, j, xi, kappa)  # issue 16 (gaps)
            if form is not None:  # |Xi| as sqrt(Xi^2): SymPy cannot differentiate an Abs of
                expr = -m.Gamma(i, j) / sp.sqrt(xi**2)  # an expression it cannot prove real,
                # which the centred run needs (ENGINE_OPTIONS); Xi is real wherever defined
            out.append(Quantity(
                f"{PREFIX}robot{i}-obstacle{o}", "inf", eps_ij_region(i, o),
                expr if form is None else (expr, form), 1.0,
                f"Lemma 5, eq 42: inf -Gamma / |Xi| over B'_ij(eps_s) - F_d(delta) for robot {i} "
                f"and obstacle {o} (Xi with the term eq 39 drops; a lower bound of eps_ij)"))
    return out


def _opaque_zero(d) -> bool:
    """``d`` cancels to exactly 0 as a rational function of its atoms (square roots and unit
    vectors taken as free symbols): then it is 0 wherever it is defined."""
    opaque = {a: sp.Dummy() for a in d.atoms(UnitX, UnitY, sp.Pow)
              if not (isinstance(a, sp.Pow) and a.exp.is_Integer)}
    return sp.cancel(sp.together(d.xreplace(opaque))) == 0


def _unit_zero(d, pairs) -> bool:
    """``d`` is 0 once, for each ``(a, b)`` of ``pairs``, ``UnitX(a, b) = a / n``, ``UnitY(a, b)
    = b / n`` and ``n^2 = a^2 + b^2`` (``n = sqrt(a^2 + b^2)``; every other atom a free
    symbol)."""
    roots = []
    for a, b in pairs:
        n, N = sp.sqrt(a**2 + b**2), sp.Dummy("n", positive=True)
        d = d.xreplace({UnitX(a, b): a / n, UnitY(a, b): b / n})
        d = d.replace(lambda e, base=a**2 + b**2: isinstance(e, sp.Pow) and e.base == base
                      and (2 * e.exp).is_Integer, lambda e, N=N: N ** int(2 * e.exp))
        roots.append((N, a**2 + b**2))
    opaque = {e: sp.Dummy() for e in d.atoms(UnitX, UnitY, sp.Pow)
              if not (isinstance(e, sp.Pow) and e.exp.is_Integer)}
    num = sp.expand(sp.fraction(sp.cancel(sp.together(d.xreplace(opaque))))[0])
    for N, n2 in roots:
        num = sp.rem(sp.Poly(num, N), sp.Poly(N**2 - n2, N)).as_expr().expand()
    return num == 0


def one_robot_form(m, i: int, j: int, xi, kappa):
    """One robot's proved form of eq 42's ``-Gamma / |Xi|``: ``-X / |Z|``, or None.

    Two steps, each proved by SymPy (a difference that cancels to exactly 0):

    * ``Gamma = J bar-beta X_1`` and ``Xi = J bar-beta Z_1``; ``J > 0`` and ``bar-beta > 0`` on
      the region (``J >= delta`` off ``F_d`` for one robot; ``bar-beta``, the other factors of
      ``beta'``, is positive in ``F'``), so ``-Gamma / |Xi| = -X_1 / |Z_1|`` there;
    * with ``u`` the unit vector of ``q - x``, ``n = ||q - x||``: ``grad J = 2 (n - r_s) u`` and
      ``eta^T hess J eta = 2 (eta . u)^2 + 2 (n - r_s) / n (1 - (eta . u)^2)`` (the second
      proved with ``|u| = |eta| = 1``, ``eta`` the obstacle's unit tangent), so ``(grad J / ||grad J||^2) eta^T hess J eta = w u``, ``w =
      (eta . u)^2 / (n - r_s) + (1 - (eta . u)^2) / n``; ``X``, ``Z`` are ``X_1``, ``Z_1``
      with ``w``.

    Without the common factors (``bar-beta`` is a product of every other ``beta'_kl``) and the
    ratio ``(n - r_s) / (n - r_s)^2`` the enclosure is much tighter: paper-fig2 at 200,000
    boxes, the sound side 161.8 -> 248.2 (obstacle 0, witness 282.5) and 46.9 -> 170.4
    (obstacle 1, witness 172.2); centred (``quantities.ENGINE_OPTIONS``, which is why ``|Z|`` is
    written ``sqrt(Z^2)``) 282.17 and 172.07, relative gaps 8.5e-4 and 2.1e-4 with the wider
    witness search of :mod:`canav_verify.certificates.wide_witness`.
    """
    if m.N != 1:
        return None
    p = m._lemma5_pieces(i, j)
    bb, qHJ = p["bbar"], p["quad_H_J"]
    X1 = -2 + p["gbij_dot_gJ"] / p["gJ2"] * qHJ
    Z1 = (p["gbbar_dot_gJ"] / bb) / p["gJ2"] * qHJ \
        + (1 - 1 / kappa) * (p["lam_grad_bbar"] / bb) ** 2 - p["quad_H_bbar"] / bb
    if not (_opaque_zero(m.Gamma(i, j) - m.J * bb * X1) and _opaque_zero(xi - m.J * bb * Z1)):
        return None
    a, b = m.q[2 * i] - m.x[0], m.q[2 * i + 1] - m.x[1]
    n, u, r_s = sp.sqrt(a**2 + b**2), (UnitX(a, b), UnitY(a, b)), m.spec.r_s
    lam = p["lam"]
    lu = lam[0] * u[0] + lam[1] * u[1]
    obstacle = lam[1].args if isinstance(lam[1], UnitX) else None  # eta = (-UnitY, UnitX)
    if obstacle is None or not _unit_zero(
            qHJ - (2 * lu**2 + (2 * n - 2 * r_s) / n * (1 - lu**2)), [(a, b), obstacle]):
        return None
    key = (i, j)
    w = lu**2 / (n - r_s) + (1 - lu**2) / n
    gb_u = sp.Add(*(m.grad_beta_terms[key][2 * i + c] * u[c] for c in range(2)))
    S_u = sp.Add(*(m.grad_beta_terms[k][2 * i + c] / m.beta_terms[k] * u[c]
                   for k in m.pair_keys if k != key for c in range(2)
                   if m.grad_beta_terms[k][2 * i + c] != 0))
    X = -2 + gb_u * w
    Z = S_u * w + (1 - 1 / kappa) * (p["lam_grad_bbar"] / bb) ** 2 - p["quad_H_bbar"] / bb
    qH2 = 2 * lu**2 + (2 * n - 2 * r_s) / n * (1 - lu**2)
    if not (_opaque_zero(X1.xreplace({qHJ: qH2}) - X)
            and _opaque_zero(Z1.xreplace({qHJ: qH2}) - Z)):
        return None
    return -X / sp.sqrt(Z**2)  # |Z|, differentiable for the centred run (see quantities)


def verdict(epsilon: float, eps_s: tuple, eps_ij_lower, *, obstacles: bool):
    """Lemma 5's verdict ``epsilon < eps_1 = min(min_ij eps_ij, eps_s)`` and ``eps_1``'s sound side.

    Only the sound (lower) sides of the ``eps_ij`` count, so ``fails`` comes from ``eps_s``
    alone. Without ``eps_ij`` (no obstacles: vacuous; or ``eps_s <= 0``: no region) the verdict
    is ``epsilon < eps_s``, at best ``inconclusive`` when there are obstacles. Returns
    ``(verdict, eps_1_lower)``, the latter None without ``eps_ij``.
    """
    lows = list(eps_ij_lower)
    if lows:
        e1 = min([eps_s[0]] + lows)
        v = HOLDS if epsilon < e1 else FAILS if epsilon >= eps_s[1] else INCONCLUSIVE
        return v, e1
    v = decide((epsilon,) * 2, "<", eps_s).verdict
    return (INCONCLUSIVE if obstacles and v != FAILS else v), None


def _eij_lower(quantities) -> list[float]:
    # only the sound (lower) sides of eps_ij count: their regions use the upper end of eps_s's
    # bracket (a superset), so their witness sides are not witnesses of the printed eps_ij
    return [unnum(b.lower) for name, b in quantities.items() if name.startswith(PREFIX)]


def _verdict_of(ctx, eps_s) -> tuple[str, float | None]:
    cert = ctx.prepared.workspace.certification
    obstacles = ctx.prepared.model.spec.n_obstacles > 0
    return verdict(cert.epsilon, eps_s, _eij_lower(ctx.quantities), obstacles=obstacles)


def derive(ctx: Context) -> Derived:
    """eps_s, eps_1's sound side, the verdict and Lemma 5's findings."""
    eps_s = eps_s_of(ctx.prepared)
    has_eij = any(n.startswith(PREFIX) for n in ctx.quantities)
    v5, eps1 = _verdict_of(ctx, eps_s)
    if has_eij:
        note = ("eps_1 = min(min_ij eps_ij, eps_s) (Lemma 5); each eps_ij (eq 42) is bounded "
                "below by inf -Gamma / |Xi| over F' & B'_ij(eps_s) - F_d(delta), with the "
                "corrected Xi (a positive bound also proves Gamma < 0); only these sound sides "
                "are used, so epsilon >= eps_1 gives 'fails' only through eps_s")
    else:
        note = ("no obstacles: F0 is empty, Lemma 5 is vacuous"
                if ctx.prepared.model.spec.n_obstacles == 0 else
                "eps_s <= 0: Lemma 5's target-distance assumption fails")
    model = Lemma5Model(
        eps_s=derived(*eps_s, "min_j inf_x (||q_j - x|| - r_s)^2 - (max_i r_i + r_j)^2 "
                      "(Lemma 5), closed form over the target-region disc", []),
        epsilon=ctx.prepared.workspace.certification.epsilon, verdict=v5, note=note,
        eps_1_lower=None if eps1 is None else num(eps1))
    return Derived(model, findings(ctx, model))


def findings(ctx: Context, model: Lemma5Model) -> tuple[FindingModel, ...]:
    """Eq 44's sign argument failing (Gamma > 0 with a witness); eps_s <= 0."""
    Q = ctx.quantities
    eij = [n for n in Q if n.startswith(PREFIX)]
    positive = [n for n in eij if unnum(Q[n].upper) < 0 and Q[n].witness is not None]
    out = []
    if positive:
        first = positive[0]
        where = first.split(":", 1)[1]
        out.append(FindingModel(
            kind="printed-inequality-violated",
            text=f"eq 44's sign argument fails: Gamma > 0 at a point of F' & B'[{where}](eps_s) "
                 f"- F_d (-Gamma/|Xi| <= {unnum(Q[first].upper):.6g} < 0 there; "
                 f"{len(positive)} of {len(eij)} robot-obstacle pairs have such a point). The "
                 "proof of Lemma 5 needs Gamma < 0; eq 43 ignores the other robots' terms of "
                 "hess J, which its d-close assumption would remove",
            witness=Q[first].witness, quantities=positive))
    eps_s = pair(model.eps_s)
    if eps_s[1] <= 0:
        out.append(FindingModel(kind="condition-unmeetable",
                                text=f"eps_s <= {eps_s[1]:.6g} <= 0: no epsilon > 0 satisfies "
                                     "Lemma 5 (its target-distance assumption fails)",
                                witness=None, quantities=[]))
    return tuple(out)


def recheck(ctx, model: Lemma5Model) -> list[Check]:
    """eps_s re-derived in arb; eps_1's sound side and the verdict re-derived."""
    es = A.arb_eps_s(**_geometry(ctx.prepared))
    got = pair(model.eps_s)
    out = [echo(KEY, "epsilon", model.epsilon, ctx.prepared.workspace.certification.epsilon)]
    if es is None:
        out.append(Check("lemma5:eps_s", got == (math.inf, math.inf), f"recorded {got}"))
    else:
        out.append(Check("lemma5:eps_s", A.lo_ok(got[0], es) and A.hi_ok(got[1], es),
                         f"recorded {got}"))
    v5, e1 = _verdict_of(ctx, got)
    if e1 is not None:
        rec = model.eps_1_lower
        out.append(Check("lemma5:eps_1", rec is not None and unnum(rec) == e1,
                         f"recorded {rec}, re-derived {e1}"))
    out.append(Check("lemma5:verdict", v5 == model.verdict,
                     f"recorded {model.verdict}, re-derived {v5}"))
    return out


def advice(model: Lemma5Model, quantities, fmt, *, n_robots: int, epsilon: float) -> Advice:
    """What would make ``epsilon < eps_1`` hold."""
    lo, hi = pair(model.eps_s)
    e = float(model.epsilon)
    v = model.verdict
    e1 = None if model.eps_1_lower is None else unnum(model.eps_1_lower)
    if v == "holds":
        hint = "vacuous: no obstacles (F0 is empty)" if "vacuous" in model.note else (
            f"holds: ε = {fmt.point(e)} < {fmt.down(e1 if e1 is not None else lo)}, the sound "
            "lower side of ε_1 = min(min ε_ij, ε_s)")
    elif v == "fails":
        hint = (f"ε < {fmt.down(lo)} (sound lower side of ε_s) would meet ε < ε_s" if lo > 0
                else "no ε > 0 works: ε_s ≤ 0, the target-distance assumption of Lemma 5 fails")
    elif e < lo:
        hint = (f"ε < ε_s is met (sound side), but the proved ε_1 ≥ {fmt.down(e1)} does not "
                "exceed ε: lower ε, or raise the box budget to tighten ε_ij" if e1 is not None
                and e1 > -math.inf else  # report (issue 19): no "ε_1 ≥ -inf"
                "ε < ε_s is met (sound side), but no lower side of min ε_ij is proved (an ε_ij "
                "at or below ε has a witness, so its branch and bound was skipped): lower ε, or "
                "a layout where Γ < 0 on B′_ij" if e1 is not None
                else "ε < ε_s is met (sound side), but ε_s ≤ 0 leaves no ε_ij region")
    else:
        hint = (f"inconclusive: ε = {fmt.point(e)} lies in the gap {fmt.bracket(lo, hi)}; "
                f"ε < {fmt.down(lo)} would meet ε < ε_s (sound side)")
    return Advice(TITLE, "ε < ε_1 ≤ ε_s", "ε_s", (lo, hi), "ε", e, hint)
