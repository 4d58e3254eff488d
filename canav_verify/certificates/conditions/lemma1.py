"""Lemma 1 (eqs 16-19): ``nu > L(delta)``, and eq 17's bound on ``||A||^2``.

Quantities: ``inf h`` over ``E & D(q) != {}`` as printed (eq 18, pairs in ``D(q)``) and over every
active pair (what ``B`` of eq 16 sums), and ``sup ||A||^2`` over ``E`` (eq 17).
"""

from __future__ import annotations

import math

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
from canav_verify.certificates.schema import FindingModel, Lemma1Model
from canav_verify.certificates.verdicts import HOLDS, decide

KEY = "lemma1"
TITLE = "Lemma 1 (eq 19)"
MODEL = Lemma1Model
E = RegionRef("E")
E_D = RegionRef("E & D(q) != {}")
_FORM = "2 sqrt(N) (2R' - r_s) / (3 sqrt(inf h))"


def quantities(prepared, *, delta, epsilon) -> list[Quantity]:
    """``inf_h_printed``, ``inf_h_active`` (N >= 2) and ``sup_A_norm2``."""
    m = prepared.model
    out = []
    if m.N >= 2:
        out += [Quantity("inf_h_printed", "inf", E_D, m.h_printed(delta), 1.0,
                         "eq 18 as printed: pairs in D(q) only"),
                Quantity("inf_h_active", "inf", E_D, m.h_active, 1.0,
                         "eq 18 over every pair closer than d_ij (what B of eq 16 sums)")]
    # eq 17: ||A||^2 = sum_j 4 (||q_j - x|| - r_s)^2, A the sensing part of grad J (eq 16)
    out.append(Quantity("sup_A_norm2", "sup", E, 4 * m.sensing, 0.5,
                        "Lemma 1, eq 17: sup ||A||^2 over E, x in the target region"))
    return out


def verdicts(model: Lemma1Model, n_robots: int) -> tuple[str, str]:
    """``(verdict, verdict_printed)``: ``nu > L`` decided on L over active pairs / as printed."""
    if n_robots < 2:
        return HOLDS, HOLDS  # vacuous: no robot pairs
    nu = (model.nu, model.nu)
    return (decide(nu, ">", pair(model.L_active)).verdict,
            decide(nu, ">", pair(model.L)).verdict)


def _spec(prepared):
    m = prepared.model
    return m.N, float(m.spec.R), float(m.spec.r_s)


def derive(ctx: Context) -> Derived:
    """Lemma 1's L (both readings of eq 18), its verdict and the eq 17/18 findings."""
    N, R, r_s = _spec(ctx.prepared)
    nu = ctx.prepared.workspace.objective.nu
    if N >= 2:
        Lp = F.L_bracket(ctx.bracket("inf_h_printed"), n_robots=N, R=R, r_s=r_s)
        La = F.L_bracket(ctx.bracket("inf_h_active"), n_robots=N, R=R, r_s=r_s)
        model = dict(
            L=derived(*Lp, _FORM + " with h as printed (eq 18)", ["inf_h_printed"]),
            L_active=derived(*La, _FORM + " with every pair closer than d_ij",
                             ["inf_h_active"]),
            note="the verdict uses h over every active pair (what B of eq 16 sums); "
                 "nu > L is required (the printed >= is decided as >)")
    else:
        model = dict(
            L=derived(0.0, 0.0, "vacuous for N = 1 (no robot pairs, D(q) is empty)", []),
            L_active=derived(0.0, 0.0, "vacuous for N = 1", []),
            note="N = 1: Lemma 1 is vacuous")
    probe = Lemma1Model(nu=nu, verdict=HOLDS, verdict_printed=HOLDS, **model)
    v, vp = verdicts(probe, N)
    out = probe.model_copy(update={"verdict": v, "verdict_printed": vp})
    return Derived(out, findings(ctx, out))


def findings(ctx: Context, model: Lemma1Model) -> tuple[FindingModel, ...]:
    """Eq 18 as printed too weak (a witness); eq 17 violated or loose."""
    N, R, r_s = _spec(ctx.prepared)
    out = []
    Q = ctx.quantities
    if N >= 2:
        hp, ha = ctx.bracket("inf_h_printed"), ctx.bracket("inf_h_active")
        if ha[1] < hp[0]:
            out.append(FindingModel(
                kind="printed-definition-unsound",
                text=(f"eq 18 as printed sums only pairs in D(q), but B of eq 16 sums every "
                      f"pair closer than d_ij: inf h over active pairs is at most "
                      f"{ha[1]:.6g} (witness) while inf h as printed is at least "
                      f"{hp[0]:.6g}, so L(delta) of eq 19 as printed is too small to "
                      "guarantee grad J != 0."),
                witness=Q["inf_h_active"].witness, quantities=["inf_h_printed", "inf_h_active"]))
    # eq 17 as printed: sup ||A||^2 = 4N(2R - r_s)^2 (with x anywhere in W)
    e17 = F.eq17_bound(R=R, r_s=r_s, n_robots=N)
    sA = ctx.bracket("sup_A_norm2")
    if sA[0] > e17[1]:
        out.append(FindingModel(kind="printed-inequality-violated",
                                text=f"eq 17 is violated: sup ||A||^2 >= {sA[0]:.6g} > "
                                     f"4N(2R' - r_s)^2 = {e17[1]:.6g}",
                                witness=Q["sup_A_norm2"].witness, quantities=["sup_A_norm2"]))
    elif sA[1] < e17[0]:
        out.append(FindingModel(
            kind="printed-bound-loose",
            text=f"eq 17 prints sup ||A||^2 = 4N(2R' - r_s)^2 = {e17[0]:.6g} (x anywhere in W); "
                 f"with x in the target region the sup is at most {sA[1]:.6g}, so L(delta) of "
                 f"eq 19 is conservative by a factor of at least "
                 f"{math.sqrt(e17[0] / sA[1]):.3g} here",
            witness=None, quantities=["sup_A_norm2"]))
    return tuple(out)


def recheck(ctx, model: Lemma1Model) -> list[Check]:
    """L re-derived in arb from the recorded ``inf h`` brackets; the verdicts re-decided."""
    N, R, r_s = _spec(ctx.prepared)
    out = [echo(KEY, "nu", model.nu, ctx.prepared.workspace.objective.nu)]
    if N >= 2:
        for key, qname in (("L", "inf_h_printed"), ("L_active", "inf_h_active")):
            lo, hi = A.arb_L(*ctx.bracket(qname), n_robots=N, R=R, r_s=r_s)
            got = pair(getattr(model, key))
            out.append(Check(f"lemma1:{key}", A.lo_ok(got[0], lo if lo is not None else 0.0)
                             and A.hi_ok(got[1], hi), f"recorded [{got[0]!r}, {got[1]!r}]"))
        v, vp = verdicts(model, N)
        out.append(Check("lemma1:verdict", v == model.verdict and vp == model.verdict_printed,
                         f"recorded {model.verdict}/{model.verdict_printed}, re-derived {v}/{vp}"))
    else:
        out.append(Check("lemma1:verdict", model.verdict == HOLDS, "N = 1: vacuous"))
    return out


def advice(model: Lemma1Model, quantities, fmt, *, n_robots: int, epsilon: float) -> Advice:
    """What would make ``nu > L`` hold, from the sides of L."""
    lo, hi = pair(model.L_active)
    nu = float(model.nu)
    v = model.verdict
    if n_robots < 2:
        hint = "vacuous for N = 1 (no robot pairs)"
    elif v == "holds":
        hint = f"holds: ν = {fmt.point(nu)} > {fmt.up(hi)}, the sound upper side of L"
    elif math.isinf(hi):
        hint = (f"ν must exceed L ≥ {fmt.down(lo)} (witness side); L has no finite sound upper "
                "side (the sound lower side of inf h is 0): no ν can be certified with these "
                "bounds (raise the budget or δ)")
    elif v == "fails":
        hint = f"ν > {fmt.up(hi)} would hold (sound side of L)"
    else:
        hint = (f"inconclusive: ν = {fmt.point(nu)} lies in the gap {fmt.bracket(lo, hi)}; "
                f"ν > {fmt.up(hi)} would hold (sound side), or raise the budget")
    if model.verdict_printed and model.verdict_printed != v:
        hint += f" (with h as printed in eq 18: {model.verdict_printed})"
    return Advice(TITLE, "ν > L(δ)", "L", (lo, hi), "ν", nu, hint)
