"""``certify``: bound the lemmas' quantities, derive L, T, S, decide every condition.

The result is the certificate of DESIGN 3.4 (a validated :class:`CertificateModel`), with the
bisection tree of every sound side so that :mod:`canav_verify.certificates.checker` can replay it
in a different arithmetic.
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import math
import platform
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import flint
import mpmath
import numpy
import numpy as np
import scipy
import sympy

from canav_verify import __version__
from canav_verify.bounds import _compile
from canav_verify.bounds.coarsen import coarsen
from canav_verify.bounds.engine import bound_inf, bound_sup
from canav_verify.bounds.options import SearchOptions
from canav_verify.bounds.witness import WitnessSearch
from canav_verify.certificates.collinear_family import find_collinear_critical_point
from canav_verify.certificates.conditions import (
    CONDITIONS,
    Context,
    derive_condition,
    noise_goal,
    overall,
)
from canav_verify.certificates.quantities import paper_quantities
from canav_verify.certificates.schema import SCHEMA_ID, BracketModel, CertificateModel
from canav_verify.certificates.verdicts import HOLDS
from canav_verify.errors import CanavError
from canav_verify.pipeline import prepare
from canav_verify.symbolic.spec import exact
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
        return json.dumps(self.to_dict(), indent=1, sort_keys=False) + "\n"


def _git_revision() -> str | None:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                             cwd=Path(__file__).parent, timeout=5)
        return out.stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def _versions() -> dict:
    return {"python": platform.python_version(), "numpy": numpy.__version__,
            "scipy": scipy.__version__, "sympy": sympy.__version__,
            "mpmath": mpmath.__version__, "python-flint": flint.__version__}


def certify(ws: Workspace, *, budget_s: float | None = None, gap: float | None = None,
            seed: int | None = None, max_boxes: int | None = None,
            find_kappa: tuple[float, float] | None = None,
            navigation_max_boxes: int | None = None,
            progress: Callable[[str, float], None] | None = None) -> Certificate:
    """Certify (or refute) the paper's sufficient conditions for a workspace.

    Parameters
    ----------
    ws : Workspace
        The validated deployment.
    budget_s, gap, seed, max_boxes : optional
        Override ``ws.certification``'s budgets: total seconds, relative gap per bracket, seed,
        boxes per bracket.
    find_kappa : (float, float), optional
        Also bracket the smallest kappa in ``[lo, hi]`` for which the navigation-function
        certificate NF holds (bisection in log kappa, :func:`canav_verify.navigation.find_kappa`).
    progress : callable ``(stage: str, fraction: float)``, optional
        Called as the work advances.

    Returns
    -------
    Certificate
    """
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
    noise = noise_goal.is_noise(prepared)  # issue 17: eq 51's inf J first, the rest at its level
    specs = paper_quantities(prepared, delta=exact(delta, "delta"),
                             epsilon=exact(eps, "epsilon"), of=(noise_goal,) if noise else None)
    provers = [cond for cond in CONDITIONS if getattr(cond, "PROVER", None)]
    total_w = sum(s.weight for s in specs) + sum(cond.WEIGHT for cond in provers)
    quantities, proofs, timings, brackets = {}, {}, {}, {}
    done_w = 0.0
    grad_floor = None
    for k, spec in enumerate(specs):
        report(spec.name, done_w / total_w)
        share = budget_s * spec.weight / total_w
        run = bound_sup if spec.kind == "sup" else bound_inf
        floor = grad_floor if spec.uses_floor else None
        # every box dimension is a coordinate in metres: bisect the widest side as it is
        options = SearchOptions(budget_s=share, max_boxes=max_boxes, gap=gap, seed=seed,
                                split="absolute")
        b = None
        if spec.name.startswith("inf_eps_ij:"):
            # Lemma 5 only asks whether eps_ij > epsilon: a witness at or below epsilon settles
            # that no budget can prove it, so the branch and bound is skipped (one box)
            probe = run(spec.expression(floor), spec.region, options=options.replace(max_boxes=1))
            if probe.upper <= eps:
                b = probe
        if b is None:
            b = run(spec.expression(floor), spec.region, options=options)
        b = _widen_sound_side(b)
        if spec.name == noise_goal.INF_J:  # issue 17 (noise): later regions use J < goal level
            specs[k + 1:] = [s for s in paper_quantities(
                prepared, delta=exact(delta, "delta"), epsilon=exact(eps, "epsilon"),
                goal=noise_goal.level_of(b.lower, delta)) if s.name != spec.name]
            total_w = sum(s.weight for s in specs) + sum(cond.WEIGHT for cond in provers)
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
    # issue 17: the collinear critical point is eq 14's; sigma^2 (eq 51) breaks its symmetry
    critical = None if noise_goal.is_noise(prepared) else _exact_critical_point(prepared, specs,
                                                                                 brackets)
    for name, b in brackets.items():
        d = b.to_dict(offset=tuple(prepared.center))
        quantities[name] = {**quantities[name], **d}
        if critical is not None and name in EXACT_WITNESS_SIDES:
            quantities[name]["exact_witness"] = critical

    records = {}
    for cond in provers:  # conditions with their own proof record (e.g. validity)
        report(cond.KEY, done_w / total_w)
        module, _, func = cond.PROVER.partition(":")
        extra = {"find_kappa": find_kappa, "max_boxes": navigation_max_boxes} \
            if cond.KEY == "navigation" else {}
        rec = getattr(importlib.import_module(module), func)(  # eq 51: F_d at the goal level
            prepared, delta=noise_goal.goal_level(prepared, brackets_pairs(brackets)), epsilon=eps, budget_s=budget_s * cond.WEIGHT / total_w,
            seed=seed, **extra)
        records[cond.KEY] = rec
        for name, (res, region) in rec.proofs.items():
            if res.tree is not None:
                proofs[name] = coarsen(res.tree, region, None).to_dict()
        proofs.update(getattr(rec, "records", {}))  # records of their own format, as they are
        done_w += cond.WEIGHT

    recorded = {name: BracketModel.model_validate(d) for name, d in quantities.items()}
    conditions, findings = {}, []
    for cond in CONDITIONS:  # registry order: a condition may use the ones before it
        out = derive_condition(cond, Context(prepared, recorded, dict(conditions),
                                             records.get(cond.KEY)))
        conditions[cond.KEY] = out.model
        findings += out.findings
    verdict, route = overall(conditions)
    effective = prepared.effective.to_dict()
    cert = {
        "schema": SCHEMA_ID,
        "verdict": verdict,
        "certified": verdict == HOLDS,
        "route": route,
        "workspace": ws.to_dict(),
        "effective_workspace": effective,
        "quantities": recorded,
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


def brackets_pairs(brackets) -> dict:
    """``name -> (lower, upper)`` of the engine's brackets."""
    return {n: (b.lower, b.upper) for n, b in brackets.items()}


def _widen_sound_side(b):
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
"""Witness sides that an exact critical point of J in F3 settles (certificates.collinear_family)."""


def _exact_critical_point(prepared, specs, brackets):
    """Look for the exact critical point of J in F3 (N >= 2) and set the witness sides."""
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
