"""Lemma 4 (eqs 32-36): ``kappa > T(delta, epsilon)``.

Quantities over ``F3(delta, epsilon)`` (eq 26, x over the target region): ``sup J``,
``inf ||grad_q J||``, ``sup ||grad beta'|| / beta'`` (eqs 33-34) and the ratio of eq 32.
"""

from __future__ import annotations

import math

import sympy as sp

from canav_verify.certificates import arb_formulas as A
from canav_verify.certificates import formulas as F
from canav_verify.certificates.conditions._base import (
    Advice,
    Check,
    Context,
    Derived,
    Quantity,
    RegionRef,
    derived,
    echo,
    pair,
)
from canav_verify.certificates.schema import FindingModel, Lemma4Model
from canav_verify.certificates.verdicts import decide

KEY = "lemma4"
TITLE = "Lemma 4 (eqs 32-36)"
MODEL = Lemma4Model
F3 = RegionRef("F3(delta, epsilon)")


def on_F3(model, epsilon):
    """``e -> e`` with every ``beta'_ij`` replaced by ``Max(beta'_ij, epsilon)``.

    On F3 every ``beta'_ij >= eps``, so the values on the region do not change; the enclosures
    of boxes that straddle the region's boundary then stay finite (a division by an enclosure
    of ``beta'_ij`` that reaches 0 would give the whole line).
    """
    clamp = {b: sp.Max(b, epsilon) for b in model.beta_terms.values()}
    return lambda e: e.xreplace(clamp)


def grad_norm(model):
    return sp.sqrt(model.grad_q_J_norm2_engine)


def floored(model, floor):
    """``||grad J||``, or ``Max(||grad J||, floor)`` once ``inf_grad_J`` proved the floor.

    On F3, ``||grad J|| >= floor`` once inf_grad_J's sound side proved it (its proof tree is
    replayed with the certificate), so the two have the same values there.
    """
    g = grad_norm(model)
    return g if floor is None or floor <= 0 else sp.Max(g, sp.Rational(floor))


def quantities(prepared, *, delta, epsilon) -> list[Quantity]:
    """``sup_J``, ``inf_grad_J``, ``sup_grad_beta_over_beta``, ``sup_ratio_eq32`` over F3."""
    m = prepared.model
    clamp = on_F3(m, epsilon)
    return [
        Quantity("sup_J", "sup", F3, m.J, 1.0, "Lemma 4, eq 33: sup J over F3"),
        Quantity("inf_grad_J", "inf", F3, grad_norm(m), 2.0,
                 "Lemma 4, eq 33: inf ||grad_q J|| over F3"),
        Quantity("sup_grad_beta_over_beta", "sup", F3, clamp(m.grad_beta_norm_over_beta), 1.0,
                 "Lemma 4, eqs 33-34: sup ||grad_q beta'|| / beta' over F3"),
        Quantity("sup_ratio_eq32", "sup", F3,
                 lambda fl: clamp(m.J * m.grad_beta_norm_over_beta) / floored(m, fl), 2.0,
                 "Lemma 4, eq 32: sup J ||grad beta'|| / (||grad J|| beta') over F3"),
    ]


def verdict(model: Lemma4Model) -> str:
    """``kappa > T`` with T of eq 32 (its tightest sound upper side)."""
    return decide((model.kappa,) * 2, ">", pair(model.T_eq32)).verdict


def _eq35(prepared):
    m = prepared.model
    return m.N, m.spec.n_obstacles, float(m.spec.R), prepared.workspace.certification.epsilon


def derive(ctx: Context) -> Derived:
    """T by eqs 32, 33 and 36, the verdict and Lemma 4's findings."""
    N, Mp, R, eps = _eq35(ctx.prepared)
    sJ, ig = ctx.bracket("sup_J"), ctx.bracket("inf_grad_J")
    sr, r32 = ctx.bracket("sup_grad_beta_over_beta"), ctx.bracket("sup_ratio_eq32")
    T33 = F.T_product_bracket(sJ, ig, sr)
    e35 = F.eq35_bound(R=R, n_robots=N, n_obstacles=Mp, epsilon=eps)
    T36 = F.T_product_bracket(sJ, ig, e35)
    # T32 <= T33 <= T36 mathematically, so each upper side bounds T32.
    T32 = (r32[0], min(r32[1], T33[1], T36[1]))
    model = Lemma4Model(
        T_eq32=derived(*T32, "sup over F3 of J ||grad beta'|| / (||grad J|| beta') (eq 32); "
                       "upper side also bounded by eqs 33 and 36", ["sup_ratio_eq32"]),
        T_eq33=derived(*T33, "sup J / inf ||grad J|| * sup ||grad beta'||/beta' (eq 33)",
                       ["sup_J", "inf_grad_J", "sup_grad_beta_over_beta"]),
        T_eq36=derived(*T36, "sup J / inf ||grad J|| * 2R'N/eps (sqrt2 (N-1) + 2M' + 1) "
                       "(eqs 35-36)", ["sup_J", "inf_grad_J"]),
        kappa=ctx.prepared.workspace.navigation.kappa, verdict="inconclusive",
        note="the verdict decides kappa > T for the weakest printed sufficient condition "
             "(eq 32), using the tightest sound upper side of eqs 32, 33 and 36")
    model = model.model_copy(update={"verdict": verdict(model)})
    return Derived(model, findings(ctx, model))


def findings(ctx: Context, model: Lemma4Model) -> tuple[FindingModel, ...]:
    """Eq 35 violated; grad J vanishing (or nearly) in F3; the conservatism of eqs 33, 36."""
    N, Mp, R, eps = _eq35(ctx.prepared)
    sJ, ig = ctx.bracket("sup_J"), ctx.bracket("inf_grad_J")
    sr = ctx.bracket("sup_grad_beta_over_beta")
    T32, T33, T36 = pair(model.T_eq32), pair(model.T_eq33), pair(model.T_eq36)
    e35 = F.eq35_bound(R=R, n_robots=N, n_obstacles=Mp, epsilon=eps)
    w = ctx.quantities["inf_grad_J"].witness
    out = []
    if sr[0] > e35[1]:
        out.append(FindingModel(kind="printed-inequality-violated",
                                text=f"eq 35 is violated: sup ||grad beta'||/beta' >= "
                                     f"{sr[0]:.6g} > {e35[1]:.6g}", witness=None,
                                quantities=["sup_grad_beta_over_beta"]))
    if ig[1] <= 0 or T32[0] == math.inf:
        out.append(FindingModel(
            kind="condition-unmeetable",
            text="inf ||grad J|| over F3 is 0: grad J vanishes exactly at a point of F3 "
                 "(two robots on a ray from the target at r_s -+ s/2 with s = 3 nu (d - s)^2, "
                 "which has a root for every nu; see certificates.critical), so T(delta, "
                 "epsilon) of eqs 32-36 is infinite and kappa > T cannot be met by any kappa "
                 "(this refutes Lemma 4's sufficient condition, not convergence itself)",
            witness=w, quantities=["inf_grad_J"]))
    elif ig[1] <= 1e-6 * max(1.0, sJ[0]):
        out.append(FindingModel(
            kind="critical-point-candidate",
            text=f"||grad J|| <= {ig[1]:.3g} at a point of F3 (witness): J has a critical "
                 f"point candidate outside F_d(delta), where the ratio of eq 32 reaches at "
                 f"least {T32[0]:.6g}; kappa > T(delta, epsilon) needs kappa above that "
                 "(and no kappa works if grad J vanishes exactly there)",
            witness=w, quantities=["inf_grad_J", "sup_ratio_eq32"]))
    if all(math.isfinite(v) and v > 0 for v in (*T32, *T33, *T36)):
        out.append(FindingModel(
            kind="conservatism",
            text=f"each step of Lemma 4 loosens T: T(eq 33) / T(eq 32) lies in "
                 f"[{T33[0] / T32[1]:.3g}, {T33[1] / T32[0]:.3g}] and T(eq 36) / T(eq 33) in "
                 f"[{T36[0] / T33[1]:.3g}, {T36[1] / T33[0]:.3g}] (ratios of the brackets)",
            witness=None, quantities=["sup_J", "inf_grad_J", "sup_ratio_eq32"]))
    return tuple(out)


def recheck(ctx, model: Lemma4Model) -> list[Check]:
    """T of eqs 33 and 36 re-derived in arb; T of eq 32 against its inputs; the verdict."""
    N, Mp, R, eps = _eq35(ctx.prepared)
    sJ, ig = ctx.bracket("sup_J"), ctx.bracket("inf_grad_J")
    sr, r32 = ctx.bracket("sup_grad_beta_over_beta"), ctx.bracket("sup_ratio_eq32")
    lo33, hi33 = A.arb_T_product(sJ, ig, sr)
    e35 = A.arb_eq35(R=R, n_robots=N, n_obstacles=Mp, epsilon=eps)
    lo36, hi36 = A.arb_T_product(sJ, ig, (e35, e35))
    T33, T36, T32 = pair(model.T_eq33), pair(model.T_eq36), pair(model.T_eq32)
    hi32 = min(r32[1], T33[1], T36[1])
    v = verdict(model)
    return [
        echo(KEY, "kappa", model.kappa, ctx.prepared.workspace.navigation.kappa),
        Check("lemma4:T_eq33", A.lo_ok(T33[0], lo33 if lo33 is not None else 0.0)
              and A.hi_ok(T33[1], hi33), f"recorded {T33}"),
        Check("lemma4:T_eq36", A.lo_ok(T36[0], lo36 if lo36 is not None else 0.0)
              and A.hi_ok(T36[1], hi36), f"recorded {T36}"),
        Check("lemma4:T_eq32", T32[0] <= r32[0] and T32[1] >= hi32, f"recorded {T32}"),
        Check("lemma4:verdict", v == model.verdict, f"recorded {model.verdict}, re-derived {v}"),
    ]


def advice(model: Lemma4Model, quantities, fmt, *, n_robots: int, epsilon: float) -> Advice:
    """What would make ``kappa > T`` hold, from the sides of T."""
    lo, hi = pair(model.T_eq32)
    ig = quantities.get("inf_grad_J")
    why = ("the sound lower side of inf ‖∇_q J‖ over F3 is 0" if ig is not None
           and pair(ig)[0] <= 0 else "eqs 32, 33 and 36 all have an infinite sound side")
    k = float(model.kappa)
    v = model.verdict
    if v == "holds":
        hint = f"holds: κ = {fmt.point(k)} > {fmt.up(hi)}, the sound upper side of T"
    elif math.isinf(lo) and lo > 0:  # report (issue 19): an infinite witness side is a proof
        hint = (f"no κ meets it: T = +∞ is proved ({why}, attained at an exact point)")
    elif math.isinf(hi):
        hint = (f"κ must exceed T ≥ {fmt.down(lo)} (witness side of eq 32); T has no finite "
                f"sound upper side ({why}): no κ can be certified with these bounds")
    elif v == "fails":
        hint = f"κ > {fmt.up(hi)} would hold (sound side of T)"
    else:
        hint = (f"inconclusive: κ = {fmt.point(k)} lies in the gap {fmt.bracket(lo, hi)}; "
                f"κ > {fmt.up(hi)} would hold (sound side), or raise the budget")
    return Advice(TITLE, "κ > T(δ, ε)", "T", (lo, hi), "κ", k, hint)
