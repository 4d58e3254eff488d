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
from canav_verify._input import provenance_extras
from canav_verify.bounds import _compile
from canav_verify.bounds.bracket import certificate_status
from canav_verify.bounds.coarsen import coarsen
from canav_verify.bounds.engine import bound_inf, bound_sup
from canav_verify.bounds.frames import reduce_rotation
from canav_verify.bounds.options import SearchOptions
from canav_verify.bounds.seeds import SeedGeometry, seed_points
from canav_verify.bounds.taylor import log_parts
from canav_verify.bounds.transform import from_transformed, log_claim, log_forms
from canav_verify.bounds.vertex import vertex_parts
from canav_verify.bounds.witness import WitnessSearch
from canav_verify.certificates.collinear_family import find_collinear_critical_point
from canav_verify.certificates.conditions import (
    CONDITIONS,
    Context,
    derive_condition,
    noise_goal,
    overall,
    unbounded_ratio,
)
from canav_verify.certificates.exact_forms import SOURCES
from canav_verify.certificates.quantities import paper_quantities
from canav_verify.certificates.schema import SCHEMA_ID, BracketModel, CertificateModel
from canav_verify.certificates.verdicts import HOLDS
from canav_verify.certificates.wide_witness import widened
from canav_verify.certificates.zero_gap import at_zero, natural_scale
from canav_verify.checker.check import UNCHECKED
from canav_verify.errors import ArgumentError, CanavError
from canav_verify.pipeline import prepare
from canav_verify.symbolic.functions import UnitX, UnitY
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

    @property
    def warnings(self) -> tuple[str, ...]:
        """One line per bracket the wall-clock cap stopped (its result depends on the clock)."""
        capped = [n for n, q in self.model.quantities.items() if q.status == "time cap"]
        if not capped:
            return ()
        cap = self.model.provenance.get("budgets", {}).get("budget_s")
        return (f"warning: the time cap (budget_s = {cap:g} s) bound before the box budget on "
                f"{', '.join(capped)}: these brackets depend on the machine's speed; raise "
                "budget_s (or lower max_boxes) for a reproducible certificate",)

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
            progress: Callable[[str, float], None] | None = None,
            workspace_source=None) -> Certificate:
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
    workspace_source : path-like or bytes, optional
        The workspace file (or its bytes) read: its SHA-256 goes into the provenance.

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
    geometry = SeedGeometry.of(prepared, delta=delta, epsilon=eps)
    # an exact critical point of J in F3 settles the sides of EXACT_WITNESS_SIDES: a sup it
    # makes +inf needs no branch and bound (issue 16; paper-fig3's sup_ratio_eq32 spent 27 s)
    infinite = set() if noise or _critical_point(prepared, specs) is None else {
        n for n, v in EXACT_WITNESS_SIDES.items() if v == math.inf}
    for k, spec in enumerate(specs):
        report(spec.name, done_w / total_w)
        share = budget_s * spec.weight / total_w
        run = bound_sup if spec.kind == "sup" else bound_inf
        floor = grad_floor if spec.uses_floor else None
        forms = spec.expression(floor)
        # every box dimension is a coordinate in metres: bisect the widest side as it is
        options = SearchOptions(budget_s=share, max_boxes=max_boxes, gap=gap, seed=seed,
                                split="absolute")
        b = None
        if spec.name.startswith("inf_eps_ij:"):
            # Lemma 5 only asks whether eps_ij > epsilon: a witness at or below epsilon settles
            # that no budget can prove it, so the branch and bound is skipped
            probe = run(forms, spec.region, options=options.replace(max_boxes=1))
            probe = _seeded(probe, spec, forms, geometry, gap)
            if probe.upper <= eps:
                b = _skipped(probe, f"skipped: a witness has eps_ij <= {probe.upper:.6g} <= "
                             f"epsilon = {eps:g}, which settles Lemma 5 for this pair (no "
                             "sound side could prove eps_ij > epsilon)")
        if b is None and spec.name in infinite and spec.kind == "sup":
            b = _skipped(run(forms, spec.region, options=options.replace(max_boxes=1)),
                         "skipped: the sup is +inf at the exact critical point of J in the "
                         "region (see exact_witness), so no sound side can be lower")
        if b is None:
            found = None
            if any("seeded" in k.split("+") for k in spec.runs):  # issue 16: seeds first
                found = _seed_point(spec, forms, geometry)
                if found[0] is not None:
                    options = options.replace(starts=(tuple(float(v) for v in found[0]),))
            b = _best_of(*_runs(run, forms, spec, options), gap=gap)
            b = _seeded(b, spec, forms, geometry, gap, found=found)
            if spec.name.startswith("inf_eps_ij:"):  # issue 16: its inf is interior
                b = widened(b, spec, _first(forms), seed=seed, gap=gap)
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
            # a transformed bracket's tree proves g = log f <= log(upper) (bounds.transform)
            where = _proof_region(spec, forms, b)
            tree = coarsen(b.proof, where, _last(log_forms(forms)), log_claim(b.sound)) \
                if b.transform == "log" else coarsen(b.proof, where, _last(forms), b.sound)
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
    # issue 16: sup R0 = +inf proved along a ray from that critical point
    ray = unbounded_ratio.settle(prepared, specs, brackets, critical, grad_floor)
    unbounded_ratio.explain_speed(prepared, specs, brackets, ray)
    for spec in specs:
        name = spec.name
        # issue 16: a bracket at 0 converges by the absolute test of zero_gap
        b = brackets[name] = at_zero(brackets[name], natural_scale(
            name, delta=delta, epsilon=eps, n_factors=len(prepared.model.pair_keys)), gap)
        d = b.to_dict(offset=tuple(prepared.center))
        d.update(status=certificate_status(b), message=_why_not(b, gap),
                 source=_source(spec, spec.expression(grad_floor if spec.uses_floor
                                                      else None), b))
        quantities[name] = {**quantities[name], **d}
        if critical is not None and name in EXACT_WITNESS_SIDES:
            quantities[name]["exact_witness"] = critical
        if ray is not None and name == unbounded_ratio.RATIO:
            quantities[name]["exact_witness"] = ray

    records = {}
    for cond in provers:  # conditions with their own proof record (e.g. validity)
        report(cond.KEY, done_w / total_w)
        module, _, func = cond.PROVER.partition(":")
        extra = {"find_kappa": find_kappa, "max_boxes": navigation_max_boxes} \
            if cond.KEY == "navigation" else {}
        if cond.KEY == "moving_target":  # issue 18: its prover reads the navigation record
            extra = {"records": dict(records), "brackets": brackets_pairs(brackets)}
            # issue 16: R0's witness starts each law's own witness search
            r0 = brackets.get(unbounded_ratio.RATIO)
            extra["r0_witness"] = None if r0 is None else r0.witness
        rec = getattr(importlib.import_module(module), func)(  # eq 51: F_d at the goal level
            prepared, delta=noise_goal.goal_level(prepared, brackets_pairs(brackets)),
            epsilon=eps, budget_s=budget_s * cond.WEIGHT / total_w,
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
            # report (issue 19/20): UTC time, workspace SHA-256, dirty flag; unchecked metadata
            **provenance_extras(workspace_source), "unchecked": list(UNCHECKED),
        },
    }
    report("done", 1.0)
    return Certificate(CertificateModel.model_validate(cert))


def _first(forms):
    """The original expression (the first form): what witness sides are evaluated with."""
    return forms[0] if isinstance(forms, tuple | list) else forms


def _last(forms):
    """The last form: the proved exact form where there is one (exact_forms), else the only."""
    return forms[-1] if isinstance(forms, tuple | list) else forms


def _runs(run, forms, spec, options):
    """The quantity's engine runs (``spec.runs``, in order, until one converges); a centred run
    the engine refuses (a jump the mean-value form cannot see, e.g. eq 51's shadow chords, or a
    derivative it cannot enclose, e.g. Lemma 5's atan2) is left out, the natural enclosure kept
    (contracted if asked)."""
    runs, kinds = [], []
    options = options.replace(max_boxes=spec.max_boxes(options.max_boxes))
    exact_form = isinstance(forms, tuple | list) and len(forms) > 1
    for kind in spec.runs:
        flags = kind.split("+")
        if exact_form and "contracted" in flags:
            # a proved exact form (exact_forms) equals the original on the region only: HC4 may
            # leave a box off the region where the two forms' enclosures are disjoint, which the
            # engine refuses; the exact form needs no contraction (it converges at the root)
            flags, kind = _without(flags, UNCONTRACTED)
        if "vertex" in flags and not _vertex_fits(forms, spec):
            # the vertex bound needs sqrt(sum of squares of affine-times-factor sums); SymPy
            # folds a one-term component into a product (one robot's 4 q^2/Max(..)^2)
            flags, kind = _without(flags, ("vertex",))
        if "taylor" in flags and not _taylor_fits(forms, spec):  # issues 16, 21 (bounds.taylor)
            flags, kind = _without(flags, ("taylor",))
        contract = "contracted" in flags
        # "smear" (with "centered"): bisect where the gradient enclosure says the objective
        # varies most, never along a dimension it does not depend on (x for sup_beta)
        split = "smear" if "smear" in flags else options.split
        tuned = {}  # "cut", "pattern": tools of the contractor's objective cut (CUT_GAP)
        if contract and {"cut", "pattern"} & set(flags):
            tuned["cut_gap"] = CUT_GAP
        if contract and "pattern" in flags:
            tuned.update(pattern=True, n_starts=0)
        boxes = options.max_boxes
        if "taylor" in flags:  # issues 16, 21: its Hessians pay numpy's per-call cost per batch
            tuned["batch"] = TAYLOR_BATCH
            boxes = max(boxes, TAYLOR_MIN_BOXES)
        run_kind = _transformed(run, "log" in flags)
        region = spec.region
        if "rotation" in flags:  # issue 16: the rotation-reduced region (sound side only)
            region = _rotation_region(spec, forms)
            if region is None:
                continue  # not proved invariant (obstacles): the run is left out
        try:  # a contracted run stops at MAX_CONTRACTIONS boxes: at most as many records
            b = run_kind(forms, region, options=options.replace(
                centered="centered" in flags, contract=contract, split=split,
                vertex="vertex" in flags, taylor="taylor" in flags,
                max_boxes=min(boxes, MAX_CONTRACTIONS) if contract else boxes, **tuned))
        except ArgumentError as exc:
            if "centered" not in flags or not str(exc).startswith("centered: the "):
                raise  # only a refused centred form (a jump, an underivable atan2) is left out
            continue
        if "contracted" in flags and not _replayable(b):
            why = (f"contracted run: {b.status}, {_n_records(b)} contraction records (the "
                   f"checker re-proves at most {MAX_CONTRACTIONS} in its time); rerun without")
            flags, kind = _without(flags, UNCONTRACTED)
            tried = b.seconds
            b = run_kind(forms, region, options=options.replace(
                centered="centered" in flags, split=split, vertex="vertex" in flags,
                taylor="taylor" in flags, max_boxes=boxes))
            b = dataclasses.replace(b, message=f"{b.message}; {why}", seconds=b.seconds + tried)
        if "rotation" in flags:  # its witnesses need not lie in the region: none kept
            b = dataclasses.replace(
                b, lower=-math.inf if spec.kind == "sup" else b.lower, witness=None,
                region=spec.region.name,
                reduction="rotation", status="budget" if b.status == "converged" else b.status,
                message=f"{b.message}; over the rotation-reduced region (sound side only)")
        runs.append(b)
        kinds.append(kind)
        if b.status in ("converged", "empty-region"):
            break  # the gap is met: a later run could move either side by less than the gap
    if not runs:  # only refused centred runs were asked for: the natural enclosure
        kind = "contracted" if any("contracted" in k.split("+") for k in spec.runs) \
            else "original"
        b = run(forms, spec.region, options=options.replace(
            contract=kind == "contracted", max_boxes=min(options.max_boxes, MAX_CONTRACTIONS)
            if kind == "contracted" else options.max_boxes))
        if kind == "contracted" and not _replayable(b):
            b, kind = run(forms, spec.region, options=options), "original"
        runs, kinds = [b], [kind]
    return runs, kinds


UNCONTRACTED = ("contracted", "cut", "pattern")
"""The run flags that need the contractor (dropped together when a run goes without it)."""


def _without(flags, drop) -> tuple[list, str]:
    """``flags`` without those in ``drop`` (``["original"]`` if none is left), and its kind."""
    kept = [f for f in flags if f not in drop] or ["original"]
    return kept, "+".join(kept)


def _rotation_region(spec, forms):
    """The region relaxed to its rotation-invariant conjuncts with the rotation about the
    model's origin fixed (:func:`canav_verify.bounds.frames.reduce_rotation`; sups only), or
    None when the objective is not proved invariant (an obstacle breaks the symmetry)."""
    moving = [s for s in spec.region.symbols if s.name.startswith("q")]
    if spec.kind != "sup" or not moving:
        return None
    try:
        return reduce_rotation(spec.region, forms, moving)[0]
    except ArgumentError:
        return None


def _proof_region(spec, forms, b):
    """The region a bracket's tree is over (the reduced one for ``reduction="rotation"``)."""
    return _rotation_region(spec, forms) if b.reduction == "rotation" else spec.region


def _vertex_fits(forms, spec) -> bool:
    """Whether some form of a sup has the shape of :mod:`canav_verify.bounds.vertex`."""
    forms = forms if isinstance(forms, tuple | list) else (forms,)
    return spec.kind == "sup" and any(vertex_parts(f, spec.region.symbols) is not None
                                      for f in forms)


TAYLOR_MIN_BOXES = 200_000
"""A ``"+taylor"`` run's box budget is at least this (the bundled budget is 20,000): paper-fig3's
``sup beta' ||grad_x J|| ||x||`` converges at 156,203 boxes, paper-fig5's at 83,693. A floor,
not a factor: only the runs that keep the flag pay (not ref-three-robots, one robot, paper-fig4),
and the CLI's default 200,000 is unchanged."""

TAYLOR_BATCH = 4096
"""Boxes bisected per step in a ``"+taylor"`` run: paper-fig3's ``sup beta' ||grad_x J|| ||x||``
converges in 156,203 boxes and 8.2 s of CPU, against 157,103 and 11.0 s at the default 1024."""

TAYLOR_MAX_DIM = 6
"""The ``"+taylor"`` flag is dropped above this many dimensions: ref-three-robots' 8-D ``sup
beta' ||grad_x J|| ||x||`` at 20k boxes had the same sides with it, in 12.5 s instead of 3.6 s
(its Hessian has 36 entries)."""


_TAYLOR_REGION_HEADS = (sympy.Max, sympy.Min, sympy.Abs, UnitX, UnitY)


def _taylor_fits(forms, spec) -> bool:
    """Whether a sup's first form is a product :mod:`canav_verify.bounds.taylor` takes, in at
    most :data:`TAYLOR_MAX_DIM` dimensions, over a region without eq 51's ``erfc`` or ``log``
    (paper-fig4: its J costs 17x per box, and the checker's fast arithmetic cannot evaluate the
    conjuncts the monotonicity test needs)."""
    if spec.kind != "sup" or spec.region.dim > TAYLOR_MAX_DIM:
        return False
    heads = sympy.sympify(spec.region.constraint).atoms(sympy.Function)
    if not all(isinstance(h, _TAYLOR_REGION_HEADS) for h in heads):
        return False
    try:
        log_parts(_first(forms), spec.region.constraint)
    except ArgumentError:
        return False
    return True


def _transformed(run, log: bool):
    """The engine run itself, or (``"log"``) a run on ``g = sum log`` of the factors with the
    gap target in absolute terms on ``g`` (a relative gap of ``f`` is ``1 - exp(-gap of g)``,
    so ``gap`` on ``g`` meets it), mapped back to ``f`` (:mod:`canav_verify.bounds.transform`)."""
    if not log:
        return run

    def run_log(forms, region, *, options):
        b = run(log_forms(forms), region, options=options.replace(gap=0.0, atol=options.gap))
        return from_transformed(b, "log")
    return run_log


CUT_GAP = 0.5
"""The raised objective cut of the ``"cut"`` and ``"pattern"`` runs (``SearchOptions.cut_gap``:
for a sup, boxes are pruned below ``w + CUT_GAP * gap |w|``, w the witness, and the sound side is
kept at least that level, so the checker's cut at the claim re-proves the records and a converged
bracket still meets the gap). ``"pattern"`` also swaps the SLSQP polish for the compass search with
boundary restoration and pattern moves (``pattern=True, n_starts=0``)."""

MAX_CONTRACTIONS = 1_000_000
"""A contracted run is kept when its tree has at most this many contraction records (it is
given at most this many boxes, and a box has at most one record), converged or stopped by the
quantity's own box budget; otherwise the quantity is bounded again without contraction, at
the full box budget. The checker decides
most removed slabs by forward enclosures and re-proves the other records in batches by its own
HC4 in directed rounding (:mod:`canav_verify.checker.directed_hc4`): paper-fig3's sup_J,
converged at 9.1e-4 with 30,255 records (27,220 after coarsening), replays in 0.9 s, 21,384
records through that HC4 in 0.6 s (the scalar arb HC4 took ~8 ms a record with its slab
refinement: 60 s for 9,928 records of a 20k-box run)."""


def _n_records(b) -> int:
    return 0 if b.proof is None else int(b.proof.contract_ids.size)


def _replayable(b) -> bool:
    """A contracted bracket the checker re-proves in about certify's time (see above), whose
    run the record cap did not stop short of the box budget."""
    capped = b.boxes >= MAX_CONTRACTIONS and b.status not in ("converged", "empty-region")
    return not capped and _n_records(b) <= MAX_CONTRACTIONS


def _best_of(runs, kinds, gap: float | None = None):
    """The run with the tightest sound side, with the best witness side of all the runs.

    Every run is over the same region (or a relaxation of it, for its sound side only), so each
    sound side is sound and each witness is a certainly feasible point: the tightest of each is
    kept (the proof tree is the sound side's). With ``gap``, a combination within it converged.
    """
    if len(runs) == 1:
        return runs[0] if kinds[0] == "original" else dataclasses.replace(
            runs[0], method=f"{runs[0].method} ({kinds[0]})")
    sup = runs[0].kind == "sup"
    k = min(range(len(runs)), key=lambda i: runs[i].sound if sup else -runs[i].sound)
    w = max(range(len(runs)), key=lambda i: runs[i].lower if sup else -runs[i].upper)
    b, bw = runs[k], runs[w]
    side = {"lower": bw.lower} if sup else {"upper": bw.upper}
    status = "converged" if any(r.status == "converged" for r in runs) else b.status
    out = dataclasses.replace(b, **side, witness=bw.witness)
    if gap is not None and status == "budget" and out.relative_gap <= gap:
        status = "converged"  # issue 16: a reduced run's sound side, another run's witness
    return dataclasses.replace(
        out, boxes=sum(r.boxes for r in runs),
        seconds=sum(r.seconds for r in runs), status=status,
        method=f"{b.method} ({kinds[k]}; runs: {', '.join(kinds)})",
        message=f"{b.message}; runs {', '.join(kinds)}: sound side from {kinds[k]}, witness "
                f"side from {kinds[w]}")


def _source(spec, forms, b) -> str:
    """Where the sound side comes from (issue 16's "sound-side source")."""
    if not math.isfinite(b.sound):
        return "none"
    name = spec.name.partition(":")[0]  # issue 16: inf_eps_ij:<pair> by its prefix
    exact_form = isinstance(forms, tuple | list) and name in SOURCES
    if exact_form:
        return SOURCES[name]
    run = b.method.partition("(")[2].partition(";")[0].rstrip(")").split("+")
    text = ("centred forms: mean-value enclosure and Lagrangian relaxation" if "centered" in run
            else "original: interval branch and bound")
    if "smear" in run:
        text += "; split by smear (gradient enclosure)"
    if "log" in run:
        text += "; bounded through g = log f = sum of the logs of its factors (monotone)"
    if "contracted" in run:
        text += "; HC4 contraction (region constraints and objective cut, recorded)"
    if "rotation" in run:
        text += ("; over the rotation-reduced region (rotation-invariant conjuncts, the "
                 "rotation about the workspace centre fixed)")
    return text


def _why_not(b, gap: float) -> str:
    """The bracket's message, with why the gap target is not met where it is not (issue 16)."""
    msg = b.message
    sound, wit = b.sound, b.witness_value
    if b.status in ("empty-region", "skipped"):
        return msg
    if b.status == "converged" or b.relative_gap <= gap:
        if not (math.isinf(wit) and wit == sound):
            return msg
    if math.isinf(wit) and wit == sound:
        why = ("unbounded above: the sup is +inf on this region (the witness side is +inf)"
               if b.kind == "sup" else "unbounded below: the inf is -inf on this region")
    elif math.isinf(sound):
        why = ("no finite sound side within the box budget (the enclosure is unbounded on some "
               "box left, e.g. a division by an enclosure that reaches 0)")
    elif math.isinf(wit):
        why = "no certainly feasible witness found"
    elif b.gap < 1e-300:
        why = f"the gap is {b.gap:.3g} in absolute terms (a value at 0)"
    else:
        why = (f"relative gap {b.relative_gap:.3g} > {gap:g}: the "
               f"{certificate_status(b)} bound first")
    return (msg + "; " if msg else "") + why


SEED_STARTS = 2
"""Structured seeds polished per quantity (the best by the float objective); the seeds sit on
the boundaries where the extrema are, so a short polish of the best few is enough."""


def _seed_point(spec, forms, geometry):
    """The best polished structured seed (:mod:`.bounds.seeds`) and its rounded ``g`` (the
    engine's sign: ``-f`` for an inf), or ``(None, -inf)``. Deterministic."""
    region = spec.region
    try:
        P = seed_points(geometry, region.names)
    except CanavError:
        return None, -math.inf
    search = WitnessSearch(_first(forms), region, "max" if spec.kind == "sup" else "min")
    ok = region.feasible(P)
    if not ok.any():
        return None, -math.inf
    F = P[ok]
    g = search.float_g(F)
    g = np.where(np.isnan(g), -np.inf, g)
    order = np.argsort(-g, kind="stable")[:SEED_STARTS]
    return search.best(np.concatenate([F, search.polish(F[order], maxiter=50)], axis=0))


def _seeded(b, spec, forms, geometry, gap: float = 0.0, found=None):
    """``b`` with its witness side improved from the structured seeds (:mod:`.bounds.seeds`).

    The seeds that are certainly feasible are polished locally; the value at the best point is
    the outward-rounded enclosure of the original form on ``[p, p]`` (a proved witness side).
    Deterministic: no random samples, no deadline. A bracket the seeds bring within the
    relative ``gap`` becomes ``converged``. ``found``: :func:`_seed_point`'s result, if known.
    """
    region = spec.region
    if b.status in ("converged", "empty-region"):
        return b
    p, r = _seed_point(spec, forms, geometry) if found is None else found
    if p is None or not math.isfinite(r):
        return b
    value = r if spec.kind == "sup" else -r
    better = value > b.lower if spec.kind == "sup" else value < b.upper
    if not better:
        return b
    if (spec.kind == "sup" and value > b.upper) or (spec.kind == "inf" and value < b.lower):
        raise CanavError(f"internal error: {spec.name}: a seeded witness value {value!r} lies "
                         f"outside the sound bracket [{b.lower!r}, {b.upper!r}]")
    w = dict(zip(region.names, (float(v) for v in p), strict=True))
    side = {"lower": float(value)} if spec.kind == "sup" else {"upper": float(value)}
    msg = (b.message + "; " if b.message else "") + "witness side from a structured seed"
    out = dataclasses.replace(b, witness=w, message=msg, **side)
    if out.status == "budget" and out.relative_gap <= gap:
        out = dataclasses.replace(out, status="converged",
                                  message=msg + f" (relative gap <= {gap:g})")
    return out


def _skipped(probe, why: str):
    """A bracket whose branch and bound was not run: the witness side only, status skipped."""
    lower, upper = (-math.inf, probe.upper) if probe.kind == "inf" else (probe.lower, math.inf)
    return dataclasses.replace(probe, lower=lower, upper=upper, boxes=0, status="skipped",
                               message=why, proof=None)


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
    E = _compile.interval_evaluator(region.symbols, [_first(spec.expression(floor))])
    LO, HI = E(lo[None, :], hi[None, :])
    side = float(LO[0, 0]) if b.kind == "sup" else float(HI[0, 0])
    if (b.kind == "sup" and side > b.upper) or (b.kind == "inf" and side < b.lower):
        raise CanavError(f"internal error: {spec.name}: the witness value {side!r} lies outside "
                         f"the sound bracket [{b.lower!r}, {b.upper!r}]")
    return dataclasses.replace(b, **({"lower": side} if b.kind == "sup" else {"upper": side}))


EXACT_WITNESS_SIDES = {"inf_grad_J": 0.0, "inf_beta_grad_J": 0.0, "sup_ratio_eq32": math.inf}
"""Witness sides that an exact critical point of J in F3 settles (certificates.collinear_family)."""


def _critical_point(prepared, specs):
    """The exact critical point of J in F3 (N >= 2; the region of ``inf_grad_J``), or None."""
    spec = next((s for s in specs if s.name == "inf_grad_J"), None)
    if spec is None or prepared.model.N < 2:
        return None
    return find_collinear_critical_point(prepared, spec.region)


def _exact_critical_point(prepared, specs, brackets):
    """Look for the exact critical point of J in F3 (N >= 2) and set the witness sides."""
    rec = _critical_point(prepared, specs)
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
            search = WitnessSearch(_first(spec.expression(floor)), region,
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
