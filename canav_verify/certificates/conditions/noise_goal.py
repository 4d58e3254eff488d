"""The communication-noise receiver's goal set (eq 51): ``inf J`` over F' and the tracking set.

For eq 51 ``J >= inf J > 0`` (``sigma^2 > 0``), so eq 22's ``F_d(delta) = {J < delta}`` is not
the goal. The tracking set is ``{J < inf J + delta}`` (robot pairs ``d_ij`` apart), and every set
the conditions use is built with its *goal level*

    g = fl_down(max(ell, 0) + delta) <= inf J + delta,

``ell`` the sound lower side of ``inf J`` over F' (x over the target region; ``J >= 0`` always,
so ``max(ell, 0)`` is sound too). ``{J < g}`` is inside the tracking set, so F3 built from it is a
superset of the true F3 and NF's region ``J >= g`` a superset of ``J >= inf J + delta``: every
sound side stays sound. For the packet-dropping receiver ``g = delta`` and nothing changes.

Which of the paper's lemmas apply is :func:`canav_verify.channel.goal_set.lemma_applicability`
(the paper states none for this receiver). A lemma that does not apply gets the verdict
``not-applicable`` (its numbers are still recorded and re-checked, for information); one that
applies only with eq 51's changes that this toolkit does not make is ``inconclusive``. The
override is :func:`derive_condition` / :func:`recheck_condition` / :func:`condition_findings`,
which ``certify``, the checker and the registry use in place of a condition's own functions.
"""

from __future__ import annotations

import dataclasses
import math
from fractions import Fraction

from canav_verify.certificates.conditions._base import (
    Advice,
    Check,
    Context,
    Derived,
    Quantity,
    RegionRef,
    num,
    pair,
    unnum,
)
from canav_verify.certificates.schema import FindingModel, NoiseGoalModel
from canav_verify.certificates.verdicts import HOLDS, INCONCLUSIVE, NOT_APPLICABLE
from canav_verify.channel.goal_set import (
    APPLIES_MODIFIED,
    DOES_NOT_APPLY,
    lemma_applicability,
    nonsmooth_features,
)
from canav_verify.errors import CanavError

KEY = "noise_goal"
TITLE = "Goal set of eq 51 (J < inf J + δ)"
MODEL = NoiseGoalModel
F_PRIME = RegionRef("F'")
INF_J = "inf_J"
_PAPER_LEMMAS = ("lemma1", "lemma4", "lemma5", "lemma6")
_NOT_COMPUTED = {"lemma1"}
"""Lemmas whose eq 51 form this toolkit does not compute (Lemma 1's ||A|| needs grad sigma^2:
``canav_verify.channel.goal_set.L_bracket_noise`` is not wired in)."""

__all__ = ["F_PRIME", "INF_J", "KEY", "MODEL", "TITLE", "advice", "condition_advice",
           "condition_findings",
           "derive", "derive_condition", "findings", "goal_level", "is_noise", "override",
           "quantities", "recheck", "recheck_condition"]


def is_noise(prepared) -> bool:
    """Whether the workspace has the communication-noise receiver (eq 51)."""
    ch = prepared.workspace.channel
    return bool(ch.enabled and ch.receiver == "communication-noise")


def quantities(prepared, *, delta, epsilon) -> list[Quantity]:
    """``inf_J`` over F' (x over the target region) for eq 51; nothing otherwise."""
    if not is_noise(prepared):
        return []
    return [Quantity(INF_J, "inf", F_PRIME, prepared.model.J, 1.0,
                     "eq 51: inf J over F', x in the target region (> 0 for the "
                     "communication-noise receiver; its sound lower side sets the tracking set "
                     "J < inf J + delta)")]


def level_of(inf_J_lower: float, delta: float) -> float:
    """``fl_down(max(ell, 0) + delta)``: a double ``<= inf J + delta``."""
    ell = float(inf_J_lower)
    ell = ell if math.isfinite(ell) and ell > 0 else 0.0  # J >= 0 always (f >= 0, g_ij >= 0)
    s = ell + float(delta)
    exact_sum = Fraction(ell) + Fraction(float(delta))
    return s if Fraction(s) <= exact_sum else math.nextafter(s, -math.inf)


def goal_level(prepared, recorded) -> float:
    """The J-level of the goal set: ``delta`` (eq 22), or :func:`level_of` for eq 51.

    Parameters
    ----------
    prepared : Prepared
    recorded : mapping of str to BracketModel or to a (lower, upper) pair
        The brackets (``inf_J`` is read for eq 51).
    """
    delta = float(prepared.workspace.certification.delta)
    if not is_noise(prepared):
        return delta
    b = recorded.get(INF_J) if hasattr(recorded, "get") else None
    if b is None:
        raise CanavError("quantities.inf_J: the communication-noise receiver's goal set needs "
                         "the bracket of inf J over F'")
    lo = pair(b)[0] if hasattr(b, "lower") else float(b[0])
    return level_of(lo, delta)


def override(key: str, prepared) -> tuple[str, str] | None:
    """``(verdict, reason)`` that replaces condition ``key``'s verdict for eq 51, or None."""
    if key not in _PAPER_LEMMAS or not is_noise(prepared):
        return None
    rows = {r.name: r for r in lemma_applicability(prepared.workspace)}
    row = rows[key]
    if row.status == DOES_NOT_APPLY:
        return NOT_APPLICABLE, "not applicable to eq 51: " + row.reason
    if row.status == APPLIES_MODIFIED and key in _NOT_COMPUTED:
        return INCONCLUSIVE, ("applies to eq 51 only in a modified form that is not computed: "
                              + row.reason)
    return None


def _replaced(model, verdict: str, note: str):
    upd = {"verdict": verdict, "note": note}
    if hasattr(model, "verdict_printed"):
        upd["verdict_printed"] = verdict
    return model.model_copy(update=upd)


def derive_condition(cond, ctx: Context) -> Derived:
    """``cond.derive(ctx)``, with the verdict of a lemma that does not apply to eq 51 replaced
    (and its findings, which are about the printed lemma, dropped)."""
    out = cond.derive(ctx)
    ov = override(cond.KEY, ctx.prepared)
    if ov is None:
        return out
    return Derived(_replaced(out.model, *ov), ())


def condition_findings(cond, ctx: Context, model) -> tuple:
    """``cond.findings``, none for an overridden lemma."""
    if override(cond.KEY, ctx.prepared) is not None:
        return ()
    return cond.findings(ctx, model)


def recheck_condition(cond, ctx, model) -> list[Check]:
    """``cond.recheck`` on the model with its computed verdict restored, and the override
    itself re-decided."""
    ov = override(cond.KEY, ctx.prepared)
    if ov is None:
        return cond.recheck(ctx, model)
    ok = model.verdict == ov[0] and model.note == ov[1]
    base = cond.derive(Context(ctx.prepared, ctx.quantities, ctx.conditions)).model
    restored = _replaced(model, base.verdict, base.note)
    if hasattr(model, "verdict_printed"):
        restored = restored.model_copy(update={"verdict_printed": base.verdict_printed})
    return [Check(f"{cond.KEY}:applicability", ok, f"recorded {model.verdict}, eq 51 gives "
                  f"{ov[0]}"), *cond.recheck(ctx, restored)]


def condition_advice(cond, model, quantities, fmt, **kw) -> Advice:
    """``cond.advice``, with the hint of a lemma that does not apply to eq 51 replaced."""
    a = cond.advice(model, quantities, fmt, **kw)
    if getattr(model, "verdict", None) != NOT_APPLICABLE:
        return a
    return dataclasses.replace(a, hint="not applicable to eq 51: J is not C^1 on F' (see the "
                               "objective-not-C1 finding); the bracket is for information")


def _applicability(ws) -> dict:
    return {r.name: {"status": r.status, "reason": r.reason} for r in lemma_applicability(ws)}


def derive(ctx: Context) -> Derived:
    """The goal level from ``inf_J``'s sound side, and the lemma table (None for eq 22)."""
    p = ctx.prepared
    if not is_noise(p):
        return Derived(None, ())
    lo, hi = ctx.bracket(INF_J)
    feat = nonsmooth_features(p.workspace)
    model = NoiseGoalModel(
        inf_J_lower=num(lo), inf_J_upper=num(hi),
        delta=float(p.workspace.certification.delta), goal_level=goal_level(p, ctx.quantities),
        tracking_set="J < goal_level (<= inf J + delta), robot pairs at least d_ij apart; F3, "
                     "Lemma 5's shells, the valid-workspace F_d and NF's region J >= goal_level "
                     "are built from it",
        shadow_rays=list(feat["shadow_rays"]), near_field_kink=feat["near_field_kink"],
        applicability=_applicability(p.workspace),
        verdict=HOLDS if math.isfinite(lo) and lo > 0 else INCONCLUSIVE)
    return Derived(model, findings(ctx, model))


def findings(ctx, model) -> tuple:
    """J is not C^1 (the kinks the NF claims must not smooth over)."""
    if model is None or not (model.shadow_rays or model.near_field_kink):
        return ()
    where = []
    if model.shadow_rays:
        where.append(f"on the tangent rays from the base station to obstacles "
                     f"{model.shadow_rays} (the chord grows like the square root of the depth "
                     "into the shadow: ||grad J|| is unbounded there)")
    if model.near_field_kink:
        where.append("on the circle ||q_j - q_b|| = near_field_m (path-loss kink)")
    return (FindingModel(
        kind="objective-not-C1",
        text="eq 51's J is continuous but not C^1 " + " and ".join(where) + ": Lemmas 1, 4, 5 "
             "and 6 argue from critical points and do not exclude a local minimum on a kink "
             "(not applicable); NF's claims are re-derived from sound enclosures of the "
             "derivatives (a kink gives Heaviside [0, 1] and DiracDelta [0, inf] factors), so a "
             "box that straddles a convex kink is never closed by a saddle claim",
        witness=None, quantities=[INF_J]),)


def recheck(ctx, model) -> list[Check]:
    """The goal level and the lemma table, re-derived from the recorded ``inf_J``."""
    p = ctx.prepared
    if not is_noise(p):
        return [Check("noise_goal:absent", model is None, "a noise goal for eq 22's receiver")]
    if model is None or INF_J not in ctx.quantities:
        return [Check("noise_goal:present", False, "eq 51 needs the noise goal and inf_J")]
    lo, hi = ctx.bracket(INF_J)
    g = goal_level(p, ctx.quantities)
    out = [Check("noise_goal:inf_J", (unnum(model.inf_J_lower), unnum(model.inf_J_upper))
                 == (lo, hi), "the bracket is the recorded inf_J"),
           Check("noise_goal:goal_level", model.goal_level == g and g <= max(lo, 0.0)
                 + model.delta and model.delta == p.workspace.certification.delta,
                 f"recorded {model.goal_level!r}, re-derived {g!r}"),
           Check("noise_goal:applicability", model.applicability == _applicability(p.workspace),
                 "the lemma table of eq 51")]
    v = HOLDS if math.isfinite(lo) and lo > 0 else INCONCLUSIVE
    out.append(Check("noise_goal:verdict", model.verdict == v, f"recorded {model.verdict}"))
    return out


def advice(model, quantities, fmt, *, n_robots: int, epsilon: float) -> Advice | None:
    """The goal set's row (None for eq 22's receiver)."""
    if model is None:
        return None
    lo, hi = unnum(model.inf_J_lower), unnum(model.inf_J_upper)
    clamp = "" if lo >= 0 else " (J >= 0: the lower side is clamped at 0)"
    hint = (f"tracking set J < {fmt.down(model.goal_level)} (sound lower side of inf J + δ)"
            f"{clamp}; Lemmas 1, 4, 5, 6: see the applicability table")
    return Advice(TITLE, "inf J > 0 bounded soundly", "inf J", (max(lo, 0.0), hi), "δ",
                  model.delta, hint)
