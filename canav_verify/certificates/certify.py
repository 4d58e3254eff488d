"""``certify``: bound the lemmas' quantities, derive L, T, S, decide every condition.

The result is the certificate of DESIGN 3.4 (a validated :class:`CertificateModel`), with the
bisection tree of every sound side so that :mod:`canav_verify.certificates.checker` can replay it
in a different arithmetic.
"""

from __future__ import annotations

import math
import platform
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from canav_verify import __version__
from canav_verify.bounds.bracket import float_to_json
from canav_verify.bounds.coarsen import coarsen
from canav_verify.certificates import formulas as F
from canav_verify.certificates.quantities import eps_s_of, paper_quantities
from canav_verify.certificates.schema import SCHEMA_ID, CertificateModel
from canav_verify.certificates.validity import check_validity
from canav_verify.certificates.verdicts import (
    FAILS,
    HOLDS,
    INCONCLUSIVE,
    combine,
    decide,
    lemma5_verdict,
)
from canav_verify.errors import CanavError
from canav_verify.pipeline import prepare
from canav_verify.workspace import Workspace

__all__ = ["Certificate", "certify"]


@dataclass(frozen=True)
class Certificate:
    """A certificate: the validated JSON model plus convenience accessors.

    Attributes
    ----------
    model : CertificateModel
    """

    model: CertificateModel

    @property
    def verdict(self) -> str:
        """Overall verdict: ``holds`` only when every condition holds."""
        return self.model.verdict

    @property
    def certified(self) -> bool:
        return self.model.certified

    def to_dict(self) -> dict:
        return self.model.model_dump(mode="json", by_alias=True)

    def to_json(self) -> str:
        import json

        return json.dumps(self.to_dict(), indent=1, sort_keys=False) + "\n"


def _num(v: float):
    return float_to_json(v)


def _derived(lo, hi, formula, inputs) -> dict:
    return {"lower": _num(lo), "upper": _num(hi), "formula": formula, "inputs": list(inputs)}


def _pair(b) -> tuple[float, float]:
    return (b.lower, b.upper)


def _witness_json(prepared, witness) -> dict | None:
    """A witness (mapping symbol name -> model-frame value) in the file's frame."""
    if witness is None:
        return None
    vals = {str(k): float(v) for k, v in dict(witness).items()}
    c = prepared.center
    q = [[vals[f"q{i}x"] + c[0], vals[f"q{i}y"] + c[1]] for i in range(prepared.model.N)
         if f"q{i}x" in vals]
    x = [vals["xx"] + c[0], vals["xy"] + c[1]] if "xx" in vals else None
    return {"q": q, "x": x}


def _git_revision() -> str | None:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                             cwd=Path(__file__).parent, timeout=5)
        return out.stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def _versions() -> dict:
    import flint
    import mpmath
    import numpy
    import scipy
    import sympy

    return {"python": platform.python_version(), "numpy": numpy.__version__,
            "scipy": scipy.__version__, "sympy": sympy.__version__,
            "mpmath": mpmath.__version__, "python-flint": flint.__version__}


def certify(ws: Workspace, *, budget_s: float | None = None, gap: float | None = None,
            seed: int | None = None, max_boxes: int | None = None,
            progress: Callable[[str, float], None] | None = None) -> Certificate:
    """Certify (or refute) the paper's sufficient conditions for a workspace.

    Parameters
    ----------
    ws : Workspace
        The validated deployment.
    budget_s, gap, seed, max_boxes : optional
        Override ``ws.certification``'s budgets: total seconds, relative gap per bracket, seed,
        boxes per bracket.
    progress : callable ``(stage: str, fraction: float)``, optional
        Called as the work advances.

    Returns
    -------
    Certificate
    """
    from canav_verify.bounds.engine import bound_inf, bound_sup

    c = ws.certification
    budget_s = c.budget_s if budget_s is None else float(budget_s)
    gap = c.gap if gap is None else float(gap)
    seed = c.seed if seed is None else int(seed)
    max_boxes = c.max_boxes if max_boxes is None else int(max_boxes)
    delta, eps = c.delta, c.epsilon
    t0 = time.perf_counter()
    report = progress or (lambda stage, frac: None)

    report("channel and model", 0.0)
    prepared = prepare(ws)
    from canav_verify.symbolic.spec import exact

    specs = paper_quantities(prepared, delta=exact(delta, "delta"),
                             epsilon=exact(eps, "epsilon"))
    # -- hook (issue 17, helper "noise"): the communication-noise receiver (eq 51) has
    # inf J > 0; bound it over F' first (its sound lower side defines the tracking set
    # J < inf J + delta, see canav_verify.channel.noise_goal; not yet wired into F3), and
    # Lemma 1's ||A||^2 is that of grad sum f (eq 17's 4 * sensing is eq 14's)
    noise = prepared.spec.receiver == "communication-noise"
    if noise:
        from canav_verify.channel.noise_goal import inf_J_spec, sup_A_norm2_spec

        specs = [inf_J_spec(prepared), *(sup_A_norm2_spec(prepared)
                                         if s.name == "sup_A_norm2" else s for s in specs)]
    # -- end of hook
    total_w = sum(s.weight for s in specs) + 2.0  # + validity
    quantities, proofs, timings, brackets = {}, {}, {}, {}
    done_w = 0.0
    grad_floor = None
    for spec in specs:
        report(spec.name, done_w / total_w)
        share = budget_s * spec.weight / total_w
        run = bound_sup if spec.kind == "sup" else bound_inf
        floor = grad_floor if spec.uses_floor else None
        # every box dimension is a coordinate in metres: bisect the widest side as it is
        b = None
        if spec.name.startswith("inf_eps_ij:"):
            # Lemma 5 only asks whether eps_ij > epsilon: a witness at or below epsilon settles
            # that no budget can prove it, so the branch and bound is skipped (one box)
            probe = run(spec.expression(floor), spec.region, budget_s=share, max_boxes=1,
                        gap=gap, seed=seed, split="absolute")
            if probe.upper <= eps:
                b = probe
        if b is None:
            b = run(spec.expression(floor), spec.region, budget_s=share, max_boxes=max_boxes,
                    gap=gap, seed=seed, split="absolute")
        b = _widen_sound_side(b)
        if spec.name == "inf_grad_J" and b.lower > 0 and math.isfinite(b.lower):
            grad_floor = b.lower
        brackets[spec.name] = b
        d = b.to_dict(offset=tuple(prepared.center))
        d["expression"] = spec.description
        d["grad_floor"] = floor
        quantities[spec.name] = d
        if b.proof is not None and math.isfinite(b.sound):
            tree = coarsen(b.proof, spec.region, spec.expression(floor), b.sound)
            proofs[spec.name] = tree.to_dict()
        timings[spec.name] = b.seconds
        done_w += spec.weight

    _share_witnesses(specs, brackets, grad_floor)
    for spec in specs:
        brackets[spec.name] = _snap_witness(brackets[spec.name], spec, prepared,
                                            grad_floor if spec.uses_floor else None)
    # hook (issue 17): critical.py's collinear critical point is eq 14's (weight 1, no
    # sigma^2); it is not a critical point of eq 51's J
    exact = None if noise else _exact_critical_point(prepared, specs, brackets)
    for name, b in brackets.items():
        d = b.to_dict(offset=tuple(prepared.center))
        quantities[name] = {**quantities[name], **d}
        if exact is not None and name in EXACT_WITNESS_SIDES:
            quantities[name]["exact_witness"] = exact

    report("validity", done_w / total_w)
    val = check_validity(prepared, delta=delta, epsilon=eps, budget_s=budget_s * 2.0 / total_w,
                         seed=seed)
    for name, (res, region) in val.proofs.items():
        if res.tree is not None:
            proofs[name] = coarsen(res.tree, region, None).to_dict()

    conditions, findings = _conditions(prepared, brackets, val)
    verdict = combine(cond["verdict"] for cond in conditions.values())
    effective = prepared.effective.to_dict()
    cert = {
        "schema": SCHEMA_ID,
        "verdict": verdict,
        "certified": verdict == HOLDS,
        "workspace": ws.to_dict(),
        "effective_workspace": effective,
        "quantities": quantities,
        "conditions": conditions,
        "findings": findings,
        "proof": proofs,
        "provenance": {
            "package": "canav-verify", "version": __version__, "git_revision": _git_revision(),
            "dependencies": _versions(), "seed": seed,
            "budgets": {"budget_s": budget_s, "gap": gap, "max_boxes": max_boxes},
            "timings_s": {**timings, "total": time.perf_counter() - t0},
        },
    }
    report("done", 1.0)
    return Certificate(CertificateModel.model_validate(cert))


SLACK = 2.0**-30
"""Relative outward widening of every recorded sound side. The checker re-proves the recorded
side in arb ball arithmetic, whose radii are stored with 30-bit precision; a claim exactly at the
engine's tightest enclosure could be out of reach of a different arithmetic, a widened claim is
not (and it is weaker, so still sound)."""


def _widen_sound_side(b):
    import dataclasses

    if b.kind == "sup" and math.isfinite(b.upper):
        return dataclasses.replace(b, upper=b.upper + SLACK * abs(b.upper))
    if b.kind == "inf" and math.isfinite(b.lower):
        return dataclasses.replace(b, lower=b.lower - SLACK * abs(b.lower))
    return b


def _snap_witness(b, spec, prepared, floor):
    """Recompute the witness side at the point the certificate records.

    The certificate writes the witness in the file's frame, ``w_file = fl(w + c)``; the point it
    denotes is ``w_file - c`` exactly, which may differ from the engine's ``w`` by an ulp. The
    witness side is re-enclosed on a tiny box around that exact point (and the point must still
    be certainly in the region), so the checker, which evaluates at ``w_file - c`` in exact
    arithmetic, sees a side the point really attains.
    """
    import dataclasses
    from fractions import Fraction

    from canav_verify.bounds import _compile

    if b.witness is None:
        return b
    region = spec.region
    c = prepared.center
    lo, hi = np.empty(region.dim), np.empty(region.dim)
    for k, n in enumerate(region.names):
        axis = 0 if n.endswith("x") else 1
        w_file = float(b.witness[n]) + float(c[axis])
        exact = Fraction(w_file) - Fraction(float(c[axis]))
        v = float(exact)
        lo[k] = v if Fraction(v) <= exact else math.nextafter(v, -math.inf)
        hi[k] = v if Fraction(v) >= exact else math.nextafter(v, math.inf)
    inside, _ = region.classify(lo[None, :], hi[None, :])
    if not bool(inside[0]):
        side = {"lower": -math.inf} if b.kind == "sup" else {"upper": math.inf}
        return dataclasses.replace(b, witness=None, **side,
                                   message=b.message + "; witness dropped (not certainly "
                                   "feasible once written in the file's frame)")
    E = _compile.interval_evaluator(region.symbols, [spec.expression(floor)])
    LO, HI = E(lo[None, :], hi[None, :])
    side = float(LO[0, 0]) if b.kind == "sup" else float(HI[0, 0])
    if (b.kind == "sup" and side > b.upper) or (b.kind == "inf" and side < b.lower):
        raise CanavError(f"internal error: {spec.name}: the witness value {side!r} lies outside "
                         f"the sound bracket [{b.lower!r}, {b.upper!r}]")
    return dataclasses.replace(b, **({"lower": side} if b.kind == "sup" else {"upper": side}))


EXACT_WITNESS_SIDES = {"inf_grad_J": 0.0, "inf_beta_grad_J": 0.0, "sup_ratio_eq32": math.inf}
"""Witness sides that an exact critical point of J in F3 settles (see certificates.critical)."""


def _exact_critical_point(prepared, specs, brackets):
    """Look for the exact critical point of J in F3 (N >= 2) and set the witness sides."""
    import dataclasses

    from canav_verify.certificates.critical import find_collinear_critical_point

    spec = next((s for s in specs if s.name == "inf_grad_J"), None)
    if spec is None or prepared.model.N < 2:
        return None
    rec = find_collinear_critical_point(prepared, spec.region)
    if rec is None:
        return None
    for name, value in EXACT_WITNESS_SIDES.items():
        b = brackets[name]
        side = "upper" if b.kind == "inf" else "lower"
        sound = b.lower if b.kind == "inf" else b.upper
        if (b.kind == "inf" and sound > value) or (b.kind == "sup" and sound < value):
            raise CanavError(f"internal error: {name}: the exact critical point contradicts the "
                             f"sound side {sound!r}")
        brackets[name] = dataclasses.replace(
            b, **{side: value}, witness=rec["point"],
            message=(b.message + "; " if b.message else "")
            + "witness side from an exact critical point of J (sign change, see exact_witness)")
    return rec


def _share_witnesses(specs, brackets: dict, grad_floor) -> None:
    """Evaluate each quantity at the witnesses of the others on the same region.

    Every witness is a certainly feasible point of its region, so it is a witness for every
    quantity over that region; the value used is the outward-rounded interval value at the
    point, so the improved witness side stays a proved bound ("the sup is at least this").
    """
    import dataclasses

    from canav_verify.bounds.witness import WitnessSearch

    by_region = {}
    for spec in specs:
        by_region.setdefault(id(spec.region), []).append(spec)
    for group in by_region.values():
        points = [brackets[s.name].witness for s in group if brackets[s.name].witness]
        if len(points) < 2:
            continue
        region = group[0].region
        P = np.array([[w[n] for n in region.names] for w in points])
        for spec in group:
            b = brackets[spec.name]
            floor = grad_floor if spec.uses_floor else None
            search = WitnessSearch(spec.expression(floor), region,
                                   "max" if spec.kind == "sup" else "min")
            g = search.rounded_g(P)
            g = np.where(np.isfinite(g), g, -np.inf)
            k = int(np.argmax(g))
            value = g[k] if spec.kind == "sup" else -g[k]
            better = value > b.lower if spec.kind == "sup" else value < b.upper
            if not better:
                continue
            w = dict(zip(region.names, (float(v) for v in P[k]), strict=True))
            if (spec.kind == "sup" and value > b.upper) or (spec.kind == "inf" and value < b.lower):
                # A feasible point beyond a sound side would mean the engine is unsound.
                raise CanavError(f"internal error: {spec.name}: witness value {value!r} lies "
                                 f"outside the sound bracket [{b.lower!r}, {b.upper!r}]")
            if spec.kind == "sup":
                new = dataclasses.replace(b, lower=float(value), witness=w)
            else:
                new = dataclasses.replace(b, upper=float(value), witness=w)
            brackets[spec.name] = dataclasses.replace(
                new, message=(b.message + "; " if b.message else "")
                + "witness side improved by another quantity's witness")


def _validity_json(prepared, val) -> dict:
    entries = {}
    for name, e in val.entries.items():
        entries[name] = {
            "statement": e["statement"], "verdict": e["verdict"], "method": e["method"],
            "detail": e.get("detail", ""),
            "witness": _witness_json(prepared, e.get("witness")),
            "witness_region": e.get("witness_region"),
        }
    return {"entries": entries, "verdict": val.verdict}


def _conditions(prepared, B: dict, val) -> tuple[dict, list]:
    ws = prepared.workspace
    m = prepared.model
    N, Mp = m.N, m.spec.n_obstacles
    R, r_s = float(m.spec.R), float(m.spec.r_s)
    nav, cert = ws.navigation, ws.certification
    findings = []

    # Lemma 1 (eq 19) --------------------------------------------------------------------
    if N >= 2:
        Lp = F.L_bracket(_pair(B["inf_h_printed"]), n_robots=N, R=R, r_s=r_s)
        La = F.L_bracket(_pair(B["inf_h_active"]), n_robots=N, R=R, r_s=r_s)
        form = "2 sqrt(N) (2R' - r_s) / (3 sqrt(inf h))"
        if m.spec.receiver == "communication-noise":  # hook (issue 17): eq 19 uses eq 17's A
            from canav_verify.channel.noise_goal import L_bracket_noise

            sA2 = _pair(B["sup_A_norm2"])
            Lp = L_bracket_noise(_pair(B["inf_h_printed"]), sA2)
            La = L_bracket_noise(_pair(B["inf_h_active"]), sA2)
            form = "sqrt(sup ||grad_q sum f||^2) / (3 sqrt(inf h)) (eq 19's argument, eq 51)"
        v_printed = decide((ws.objective.nu,) * 2, ">", Lp).verdict
        v_active = decide((ws.objective.nu,) * 2, ">", La).verdict
        lemma1 = {
            "L": _derived(*Lp, form + " with h as printed (eq 18)", ["inf_h_printed"]),
            "L_active": _derived(*La, form + " with every pair closer than d_ij",
                                 ["inf_h_active"]),
            "nu": ws.objective.nu, "verdict_printed": v_printed, "verdict": v_active,
            "note": "the verdict uses h over every active pair (what B of eq 16 sums); "
                    "nu > L is required (the printed >= is decided as >)",
        }
        hp, ha = B["inf_h_printed"], B["inf_h_active"]
        if ha.upper < hp.lower:
            findings.append({
                "kind": "printed-definition-unsound",
                "text": (f"eq 18 as printed sums only pairs in D(q), but B of eq 16 sums every "
                         f"pair closer than d_ij: inf h over active pairs is at most "
                         f"{ha.upper:.6g} (witness) while inf h as printed is at least "
                         f"{hp.lower:.6g}, so L(delta) of eq 19 as printed is too small to "
                         "guarantee grad J != 0."),
                "witness": _witness_json(prepared, ha.witness),
                "quantities": ["inf_h_printed", "inf_h_active"],
            })
    else:
        lemma1 = {
            "L": _derived(0.0, 0.0, "vacuous for N = 1 (no robot pairs, D(q) is empty)", []),
            "L_active": _derived(0.0, 0.0, "vacuous for N = 1", []),
            "nu": ws.objective.nu, "verdict_printed": HOLDS, "verdict": HOLDS,
            "note": "N = 1: Lemma 1 is vacuous",
        }

    # eq 17 as printed: sup ||A||^2 = 4N(2R - r_s)^2 (with x anywhere in W)
    e17 = F.eq17_bound(R=R, r_s=r_s, n_robots=N)
    sA = B["sup_A_norm2"]
    if sA.lower > e17[1]:
        findings.append({"kind": "printed-inequality-violated",
                         "text": f"eq 17 is violated: sup ||A||^2 >= {sA.lower:.6g} > "
                                 f"4N(2R' - r_s)^2 = {e17[1]:.6g}",
                         "witness": _witness_json(prepared, sA.witness),
                         "quantities": ["sup_A_norm2"]})
    elif sA.upper < e17[0]:
        findings.append({"kind": "printed-bound-loose",
                         "text": f"eq 17 prints sup ||A||^2 = 4N(2R' - r_s)^2 = {e17[0]:.6g} (x "
                                 f"anywhere in W); with x in the target region the sup is at most "
                                 f"{sA.upper:.6g}, so L(delta) of eq 19 is conservative by a factor "
                                 f"of at least {math.sqrt(e17[0] / sA.upper):.3g} here",
                         "witness": None, "quantities": ["sup_A_norm2"]})

    # Lemma 4 (eqs 32, 33, 36) ------------------------------------------------------------
    sJ, ig, sr, r32 = B["sup_J"], B["inf_grad_J"], B["sup_grad_beta_over_beta"], B["sup_ratio_eq32"]
    T33 = F.T_product_bracket(_pair(sJ), _pair(ig), _pair(sr))
    e35 = F.eq35_bound(R=R, n_robots=N, n_obstacles=Mp, epsilon=cert.epsilon)
    T36 = F.T_product_bracket(_pair(sJ), _pair(ig), e35)
    # T32 <= T33 <= T36 mathematically, so each upper side bounds T32.
    T32 = (r32.lower, min(r32.upper, T33[1], T36[1]))
    kappa = nav.kappa
    v4 = decide((kappa, kappa), ">", T32).verdict
    lemma4 = {
        "T_eq32": _derived(*T32, "sup over F3 of J ||grad beta'|| / (||grad J|| beta') (eq 32); "
                           "upper side also bounded by eqs 33 and 36", ["sup_ratio_eq32"]),
        "T_eq33": _derived(*T33, "sup J / inf ||grad J|| * sup ||grad beta'||/beta' (eq 33)",
                           ["sup_J", "inf_grad_J", "sup_grad_beta_over_beta"]),
        "T_eq36": _derived(*T36, "sup J / inf ||grad J|| * 2R'N/eps (sqrt2 (N-1) + 2M' + 1) "
                           "(eqs 35-36)", ["sup_J", "inf_grad_J"]),
        "kappa": kappa, "verdict": v4,
        "note": "the verdict decides kappa > T for the weakest printed sufficient condition "
                "(eq 32), using the tightest sound upper side of eqs 32, 33 and 36",
    }
    if sr.lower > e35[1]:
        findings.append({"kind": "printed-inequality-violated",
                         "text": f"eq 35 is violated: sup ||grad beta'||/beta' >= {sr.lower:.6g} "
                                 f"> {e35[1]:.6g}", "witness": None,
                         "quantities": ["sup_grad_beta_over_beta"]})
    if ig.upper <= 0 or T32[0] == math.inf:
        findings.append({
            "kind": "condition-unmeetable",
            "text": "inf ||grad J|| over F3 is 0: grad J vanishes exactly at a point of F3 "
                    "(two robots on a ray from the target at r_s -+ s/2 with s = 3 nu (d - s)^2, "
                    "which has a root for every nu; see certificates.critical), so T(delta, "
                    "epsilon) of eqs 32-36 is infinite and kappa > T cannot be met by any kappa "
                    "(this refutes Lemma 4's sufficient condition, not convergence itself)",
            "witness": _witness_json(prepared, ig.witness),
            "quantities": ["inf_grad_J"]})
    elif ig.upper <= 1e-6 * max(1.0, sJ.lower):
        findings.append({
            "kind": "critical-point-candidate",
            "text": f"||grad J|| <= {ig.upper:.3g} at a point of F3 (witness): J has a critical "
                    f"point candidate outside F_d(delta), where the ratio of eq 32 reaches at "
                    f"least {T32[0]:.6g}; kappa > T(delta, epsilon) needs kappa above that "
                    "(and no kappa works if grad J vanishes exactly there)",
            "witness": _witness_json(prepared, ig.witness),
            "quantities": ["inf_grad_J", "sup_ratio_eq32"]})
    if all(math.isfinite(v) and v > 0 for v in (*T32, *T33, *T36)):
        findings.append({
            "kind": "conservatism",
            "text": f"each step of Lemma 4 loosens T: T(eq 33) / T(eq 32) lies in "
                    f"[{T33[0] / T32[1]:.3g}, {T33[1] / T32[0]:.3g}] and T(eq 36) / T(eq 33) in "
                    f"[{T36[0] / T33[1]:.3g}, {T36[1] / T33[0]:.3g}] (ratios of the brackets)",
            "witness": None, "quantities": ["sup_J", "inf_grad_J", "sup_ratio_eq32"]})

    # Lemma 5 ----------------------------------------------------------------------------
    eps_s = eps_s_of(prepared)
    eij = {name: _pair(b) for name, b in B.items() if name.startswith("inf_eps_ij:")}
    obstacles = Mp > 0
    # only the sound (lower) sides of eps_ij count: their regions use the upper end of eps_s's
    # bracket (a superset), so their witness sides are not witnesses of the printed eps_ij
    v5, eps1 = lemma5_verdict(cert.epsilon, eps_s, [lo for lo, _ in eij.values()],
                              obstacles=obstacles)
    if eij:
        note = ("eps_1 = min(min_ij eps_ij, eps_s) (Lemma 5); each eps_ij (eq 42) is bounded "
                "below by inf -Gamma / |Xi| over F' & B'_ij(eps_s) - F_d(delta), with the "
                "corrected Xi (a positive bound also proves Gamma < 0); only these sound sides "
                "are used, so epsilon >= eps_1 gives 'fails' only through eps_s")
    else:
        note = ("no obstacles: F0 is empty, Lemma 5 is vacuous" if not obstacles else
                "eps_s <= 0: Lemma 5's target-distance assumption fails")
    lemma5 = {
        "eps_s": _derived(*eps_s, "min_j inf_x (||q_j - x|| - r_s)^2 - (max_i r_i + r_j)^2 "
                          "(Lemma 5), closed form over the target-region disc", []),
        "epsilon": cert.epsilon,
        "verdict": v5,
        "note": note,
    }
    if eij:
        lemma5["eps_1_lower"] = _num(eps1)
    positive = [name for name in eij if B[name].upper < 0 and B[name].witness is not None]
    if positive:
        first = positive[0]
        pair = first.split(":", 1)[1]
        findings.append({
            "kind": "printed-inequality-violated",
            "text": f"eq 44's sign argument fails: Gamma > 0 at a point of F' & B'[{pair}](eps_s) "
                    f"- F_d (-Gamma/|Xi| <= {B[first].upper:.6g} < 0 there; {len(positive)} of "
                    f"{len(eij)} robot-obstacle pairs have such a point). The proof of Lemma 5 "
                    "needs Gamma < 0; eq 43 ignores the other robots' terms of hess J, which its "
                    "d-close assumption would remove",
            "witness": _witness_json(prepared, B[first].witness), "quantities": positive})
    if eps_s[1] <= 0:
        findings.append({"kind": "condition-unmeetable",
                         "text": f"eps_s <= {eps_s[1]:.6g} <= 0: no epsilon > 0 satisfies "
                                 "Lemma 5 (its target-distance assumption fails)",
                         "witness": None, "quantities": []})

    # Lemma 6 (eqs 48-49) -----------------------------------------------------------------
    sig = F.sigma_max_bracket(ws.target.Phi)
    lS = F.log10_S_bracket(inf_beta_grad_J=_pair(B["inf_beta_grad_J"]), sup_J=_pair(sJ),
                           sup_beta=_pair(B["sup_beta"]),
                           sup_beta_grad_x_J_norm_x=_pair(B["sup_beta_grad_x_J_norm_x"]),
                           T=T32, kappa=kappa)
    log10_mu = nav.log10_mu_value
    if sig[1] == 0.0:
        v6 = HOLDS if lS[0] > -math.inf else FAILS if lS[1] == -math.inf else INCONCLUSIVE
    else:
        lsig = (math.log10(sig[0]) if sig[0] > 0 else -math.inf, math.log10(sig[1]))
        lsig = (math.nextafter(lsig[0], -math.inf), math.nextafter(lsig[1], math.inf))
        rhs = (log10_mu + lS[0], log10_mu + lS[1])
        rhs = (math.nextafter(rhs[0], -math.inf), math.nextafter(rhs[1], math.inf))
        v6 = decide(lsig, "<", rhs).verdict
    lemma6 = {
        "log10_S": _derived(*lS, "log10 of (inf beta'||grad J||)^2 max(kappa - T, 0)^2 / "
                            "(kappa^2 [(sup J)^kappa + sup beta']^(1+1/kappa) sup beta'||grad_x "
                            "J|| ||x||), derived from eq 48",
                            ["inf_beta_grad_J", "sup_J", "sup_beta", "sup_beta_grad_x_J_norm_x",
                             "sup_ratio_eq32"]),
        "sigma_max_Phi": _derived(*sig, "largest singular value of Phi (closed form)", []),
        "log10_mu": log10_mu, "verdict": v6,
        "note": "S covers the whole right-hand side of eq 49 divided by mu; Lemma 6 establishes "
                "d phi/dt < 0 on F3 only",
    }
    validity = _validity_json(prepared, val)
    for name, e in validity["entries"].items():
        if e["verdict"] == FAILS and e["witness"] is not None:
            findings.append({"kind": "assumption-fails",
                             "text": f"valid-workspace assumption '{name}' fails as printed: "
                                     f"{e['detail']}", "witness": e["witness"],
                             "quantities": []})
    conditions = {"lemma1": lemma1, "lemma4": lemma4, "lemma5": lemma5, "lemma6": lemma6,
                  "validity": validity}
    return conditions, findings

