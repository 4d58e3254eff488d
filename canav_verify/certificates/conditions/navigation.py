"""NF(kappa, delta): phi is a navigation function on F' (DESIGN section 6, issue 14).

The repaired route: for every target position of the region, every critical point of phi (and of
``psi = ln J - ln(beta') / kappa``, since ``phi^kappa = sigmoid(kappa psi)``) in the interior of F'
with ``J >= delta`` is a strict saddle. The proof is :mod:`canav_verify.navigation`'s branch and
bound over ``(q, x)``, recorded under ``certificate["proof"]["navigation"]``; the checker replays
it through ``ctx.tools.recheck_navigation`` (:mod:`canav_verify.checker.navigation_replay`: arb, the
checker's own printer, no bound engine).
"""

from __future__ import annotations

import math

from canav_verify.certificates.conditions._base import Advice, Check, Context, Derived, pair
from canav_verify.certificates.conditions.noise_goal import goal_level
from canav_verify.certificates.schema import FindingModel, NavigationModel
from canav_verify.navigation.conditions import STATEMENT
from canav_verify.navigation.record import CLAIM_NAMES, SADDLES

KEY = "navigation"
TITLE = "Navigation function NF(κ, δ)"
MODEL = NavigationModel
PROVER = "canav_verify.navigation.certificate:prove_for_certificate"
WEIGHT = 4.0
PROOF = "navigation"
"""The name of the record under ``certificate["proof"]``."""

__all__ = ["KEY", "MODEL", "PROVER", "TITLE", "WEIGHT", "advice", "derive", "findings",
           "quantities", "recheck"]


def quantities(prepared, *, delta, epsilon) -> list:
    """NF brings its own proof: no bracketed quantity."""
    return []


def _paper_T(ctx) -> float | None:
    lemma4 = ctx.conditions.get("lemma4")
    return None if lemma4 is None else pair(lemma4.T_eq32)[1]


def derive(ctx: Context) -> Derived:
    """The verdict and counts of the prover's result (``ctx.own``)."""
    out = ctx.own
    r = out.result
    T = _paper_T(ctx)
    kb = out.kappa_bracket
    model = NavigationModel(
        verdict=r.verdict, status=r.status, kappa=r.kappa, delta=r.delta,
        leaf_counts=dict(r.counts), boxes=r.boxes,
        failure_witness=r.witness, undecided_volume=r.undecided_volume,
        undecided_fraction=(r.undecided_volume / r.region_volume if r.region_volume > 0
                            else 0.0),
        undecided_boxes=list(r.undecided_boxes[:5]),
        critical_points=list(r.critical_points[:20]),
        paper_T_eq32=T if T is not None and math.isfinite(T) else None,
        kappa_bracket=None if kb is None else kb.to_dict(),
        statement=STATEMENT, message=r.message)
    return Derived(model, findings(ctx, model))


def findings(ctx, model: NavigationModel) -> tuple:
    """A proved spurious local minimum; NF certified where the paper's T is infinite or larger."""
    out = []
    if model.verdict == "fails" and model.failure_witness is not None:
        w = model.failure_witness
        out.append(FindingModel(
            kind="spurious-local-minimum",
            text=f"phi has a strict local minimum with J = {w['J']:.6g} >= delta = "
                 f"{model.delta:g} at kappa = {model.kappa:g} (Krawczyk: a unique critical point "
                 "in a small box; interval Hessian of psi positive definite): robots started in "
                 "its basin stop there",
            witness={"q": w["q"], "x": w["x"]}, quantities=[]))
    T = model.paper_T_eq32
    if model.verdict == "holds" and (T is None or T > model.kappa):
        Ttext = ("Lemma 4's T(eq 32) is infinite (no kappa meets it)" if T is None else
                 f"Lemma 4 asks kappa > T(eq 32) <= {T:.6g}, {T / model.kappa:.3g} times this "
                 "kappa")
        out.append(FindingModel(
            kind="navigation-certified-beyond-lemmas",
            text=f"phi is a navigation function at kappa = {model.kappa:g} (every critical point "
                 f"with J >= delta is a strict saddle, proved), although {Ttext}: the paper's "
                 "sufficient conditions are far from necessary here",
            witness=None, quantities=[]))
    return tuple(out)


def recheck(ctx, model: NavigationModel) -> list[Check]:
    """Replay the recorded proof in arb; the model must state what the record proves."""
    rec = ctx.proof.get(PROOF)
    if rec is None:
        return [Check("navigation:proof", False, "no proof record 'navigation'")]
    if ctx.tools is None:
        return [Check("navigation:proof", False, "no checker tools to replay the record")]
    problems = ctx.tools.recheck_navigation(rec)
    out = [Check("navigation:proof", not problems, "; ".join(problems[:5]) or
                 f"{sum(model.leaf_counts.values())} leaves re-proved")]
    ws = ctx.prepared.workspace
    level = goal_level(ctx.prepared, ctx.quantities)  # issue 17: eq 51's J < inf J + delta
    same = (rec.get("verdict") == model.verdict
            and float.fromhex(rec.get("kappa", "nan")) == model.kappa == ws.navigation.kappa
            and float.fromhex(rec.get("delta", "nan")) == model.delta == level)
    out.append(Check("navigation:verdict", same, f"recorded {model.verdict} at kappa "
                     f"{model.kappa}, the record says {rec.get('verdict')}"))
    return out


def advice(model: NavigationModel, quantities, fmt, *, n_robots: int, epsilon: float) -> Advice:
    """What NF decided, and what would decide it."""
    c = model.leaf_counts
    if model.verdict == "holds":
        saddles = sum(c.get(CLAIM_NAMES[k], 0) for k in SADDLES)  # every saddle claim form
        free = c.get("no_critical_point", 0) + c.get("no_critical_hc4", 0)  # both no-critical-point claims
        hint = (f"certified: {saddles} saddle, {free} "
                f"no-critical-point, {c.get('radial', 0)} radial and {c.get('outside', 0)} "
                "outside leaves")
        if c.get("covered"):  # a split record: FAR's leaves inside NEAR (navigation/relative.py)
            hint += f" ({c['covered']} covered leaves closed by the NEAR tree over (a, x))"
    elif model.verdict == "fails":
        hint = "a spurious local minimum is proved: raise κ (canav certify --find-kappa)"
    else:
        hint = (f"undecided on {model.undecided_fraction:.3g} of the root box: raise "
                "certification.navigation_max_boxes or navigation_budget_s")
    kb = model.kappa_bracket
    bracket = None
    if kb is not None:
        bracket = (kb["lower"] if kb["lower"] is not None else 0.0,
                   kb["upper"] if kb["upper"] is not None else math.inf)
    return Advice(TITLE, "every critical point with J ≥ δ is a strict saddle",
                  "smallest certified κ" if kb else "", bracket, "κ", model.kappa, hint)
