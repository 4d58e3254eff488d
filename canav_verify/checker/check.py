"""``check_certificate``: re-verify a certificate with the checker's own machinery.

A certificate is accepted only when

1. it validates against the certificate schema;
2. the echoed workspace validates and the channel step reproduces the recorded effective
   workspace exactly;
3. every sound side of every bracket is re-proved: the checker builds the region from the name
   the bracket records (:mod:`.rebuilt_regions`), reads the recorded bisection tree
   (:mod:`.tree_reader`) and replays it (:mod:`.leaf_replay`, code from :mod:`.arb_code`):
   all leaves at once in vectorised directed-rounding intervals (:mod:`.directed`), then leaf
   by leaf in arb where that does not decide; recorded contractions are re-proved slab by slab
   (:mod:`.contraction_replay`); a finite sound side without a tree is rejected, and a leaf
   that does not re-prove within :data:`REFINE_DEPTH` extra bisections fails the item at once;
4. every witness lies in its region and attains its witness side, re-evaluated in arb;
5. every condition (:mod:`canav_verify.certificates.conditions`) re-checks its derived numbers
   in arb or exactly and re-decides its verdict by the rule that derived it; its findings are
   re-derived, and a missing or made-up finding fails;
6. the overall verdict follows from the conditions.

Nothing here (nor anything it imports) uses the bound engine, its regions, its interval
arithmetic or its code generation (``tests/test_checker_imports.py``). What is not re-checked
(names, description, provenance, timings, box counts, statuses, messages) is listed in
:data:`UNCHECKED`.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

from flint import arb, ctx
from pydantic import ValidationError

from canav_verify import _input
from canav_verify.certificates import conditions as C
from canav_verify.certificates.conditions import (
    CONDITIONS,
    Check,
    CheckContext,
    Context,
    condition_findings,
    noise_goal,
    recheck_condition,
)
from canav_verify.certificates.conditions._base import unnum
from canav_verify.certificates.conditions.lemma4 import F3
from canav_verify.certificates.conditions.moving_target import RATIO, _numerator, law_pieces
from canav_verify.certificates.schema import CertificateModel
from canav_verify.certificates.verdicts import HOLDS
from canav_verify.checker.arb_code import arb_code
from canav_verify.checker.exact_witness import verify_exact_witness
from canav_verify.checker.law_ray_replay import recheck_law_ray
from canav_verify.checker.leaf_replay import replay_tree
from canav_verify.checker.moving_off_saddle_replay import recheck_off_saddle
from canav_verify.checker.moving_replay import recheck_moving_witness
from canav_verify.checker.navigation_replay import recheck_navigation
from canav_verify.checker.rebuilt_regions import (
    quantity_region,
    required_emptiness,
    validity_region,
)
from canav_verify.checker.rotation import RotationError, rotation_reduced
from canav_verify.checker.transformed import TransformError, transformed
from canav_verify.checker.tree_reader import TreeError, read_tree
from canav_verify.checker.unbounded_replay import verify_ray
from canav_verify.errors import CanavError
from canav_verify.pipeline import prepare
from canav_verify.symbolic.spec import exact
from canav_verify.workspace import Workspace

__all__ = ["REFINE_DEPTH", "UNCHECKED", "CheckItem", "CheckReport", "check_certificate",
           "load_certificate"]

REFINE_DEPTH = 4
"""Levels of extra bisection the replay may spend on a leaf whose arb enclosure is looser than
the engine's (ball and interval enclosures differ); a leaf that needs more fails at once, so a
false claim is rejected quickly. It never lets a false claim pass."""

UNCHECKED = ("workspace.name", "workspace.description", "provenance",
             "quantities.*.seconds", "quantities.*.boxes", "quantities.*.status",
             "quantities.*.message", "quantities.*.method", "quantities.*.expression",
             "conditions.*.note", "conditions.*.*.formula",
             "conditions.validity.entries.*.statement/method/detail")
"""Fields the checker does not vouch for: metadata, shown by the report as such."""

EXACT_SIDES = {"inf_grad_J": 0.0, "inf_beta_grad_J": 0.0, "sup_ratio_eq32": math.inf,
               RATIO: math.inf}
"""The witness sides an exact critical point of J settles."""


CheckItem = Check
"""One check: what was checked, whether it passed, and why (the conditions' ``Check``, under the
checker's public name; one class, not two twins)."""


@dataclass(frozen=True)
class CheckReport:
    """Outcome of :func:`check_certificate`.

    Attributes
    ----------
    items : tuple of CheckItem
    seconds : float
    ok : bool
        True when every item passed.
    """

    items: tuple
    seconds: float

    @property
    def ok(self) -> bool:
        return all(i.ok for i in self.items)

    @property
    def failures(self) -> tuple:
        return tuple(i for i in self.items if not i.ok)


def load_certificate(path) -> dict:
    """Read a ``certificate.json`` through the one input boundary (:mod:`canav_verify._input`):
    a bad file or a file that is not a certificate raises :class:`CanavError` (exit 2)."""
    return _input.load_certificate(path)


def check_certificate(data: dict, *, prec: int = 64,
                      progress: Callable[[str, float], None] | None = None) -> CheckReport:
    """Re-verify a certificate (a parsed ``certificate.json``).

    Parameters
    ----------
    data : dict
    prec : int
        arb working precision (bits) of the tree replays.
    progress : callable ``(stage, fraction)``, optional
    """
    t0 = time.perf_counter()
    items: list[CheckItem] = []
    report = progress or (lambda s, f: None)

    def add(name, ok, message="", seconds=0.0):
        items.append(CheckItem(name, bool(ok), message, seconds))

    try:
        cm = CertificateModel.model_validate(data)
    except ValidationError as exc:
        err = exc.errors(include_url=False)[0]
        loc = ".".join(str(p) for p in err["loc"])
        add("schema", False, f"{loc}: {err['msg']}")
        return CheckReport(tuple(items), time.perf_counter() - t0)
    add("schema", True)
    try:
        prepared = prepare(Workspace.from_dict(dict(cm.workspace)))
    except CanavError as exc:
        add("workspace", False, str(exc))
        return CheckReport(tuple(items), time.perf_counter() - t0)
    eff = json.loads(json.dumps(prepared.effective.to_dict()))
    same = eff == cm.effective_workspace
    add("effective_workspace", same, "" if same else "the channel step does not reproduce the "
        "recorded effective workspace")
    _check_quantities(cm, prepared, prec, add, report)
    _check_conditions(cm, prepared, add, _Tools(cm, prepared, prec))
    return CheckReport(tuple(items), time.perf_counter() - t0)


def _forms(expr) -> list:
    return list(expr) if isinstance(expr, list | tuple) else [expr]


def _check_quantities(cm, prepared, prec, add, report):
    c = cm.workspace["certification"]
    defs = {q.name: q for q in C.quantities(prepared, delta=exact(c["delta"], "delta"),
                                            epsilon=exact(c["epsilon"], "epsilon"))}
    Q = cm.quantities
    missing, extra = sorted(set(defs) - set(Q)), sorted(set(Q) - set(defs))
    add("quantities:names", not missing and not extra,
        f"missing {missing}, unexpected {extra}" if missing or extra else "")
    eps_s_hi = unnum(cm.conditions.lemma5.eps_s.upper)
    goal = _goal(prepared, Q)
    for k, (name, b) in enumerate(Q.items()):
        if name not in defs:
            continue
        report(name, k / max(len(Q), 1))
        q = defs[name]
        if b.kind != q.kind:
            add(f"{name}:kind", False, f"recorded {b.kind!r}, expected {q.kind!r}")
            continue
        if b.region != q.region.name:
            add(f"{name}:region", False, f"recorded {b.region!r}, the condition bounds it over "
                f"{q.region.name!r}")
            continue
        region = quantity_region(prepared, b.region, delta=c["delta"], epsilon=c["epsilon"],
                                 eps_s_upper=eps_s_hi, goal=goal)
        if region is None:
            add(f"{name}:region", False, f"no region named {b.region!r}")
            continue
        floor = b.grad_floor
        if callable(q.expr) and floor is not None:
            g = Q.get("inf_grad_J")
            ok = g is not None and unnum(g.lower) >= floor and "inf_grad_J" in cm.proof
            add(f"{name}:grad_floor", ok, "" if ok else
                "the floor of ||grad J|| is not backed by a proved inf_grad_J")
        elif floor is not None:
            add(f"{name}:grad_floor", False, "a floor on a quantity that takes none")
            continue
        expr = q.expr(floor) if callable(q.expr) else q.expr
        _check_sound_side(name, q.kind, expr, b, region, cm.proof, prec, add)
        _check_witness(name, q.kind, expr, b, region, prepared, add)


def _goal(prepared, quantities) -> float | None:
    """Eq 51's goal level from the recorded ``inf_J`` (issue 17; its sound side is re-proved
    with the other brackets), None for eq 22's F_d; an eq 51 certificate without ``inf_J``
    gets the level 0 + delta, which fails the noise-goal re-check."""
    if not noise_goal.is_noise(prepared):
        return None
    if noise_goal.INF_J not in quantities:
        return float(prepared.workspace.certification.delta)
    return noise_goal.goal_level(prepared, quantities)


def _check_sound_side(name, kind, expr, b, region, proof, prec, add):
    t = time.perf_counter()
    sound = unnum(b.upper) if kind == "sup" else unnum(b.lower)
    if unnum(b.lower) > unnum(b.upper):
        add(f"{name}:bracket", False, f"lower {b.lower!r} > upper {b.upper!r}")
        return
    if math.isinf(sound):
        add(f"{name}:sound-side", True, "infinite (nothing to prove)")
        return
    if name not in proof:
        add(f"{name}:sound-side", False, "a finite sound side without a proof tree")
        return
    try:
        tree = read_tree(proof[name])
    except TreeError as exc:
        add(f"{name}:sound-side", False, f"unreadable proof tree: {exc}")
        return
    if tree.kind not in (kind, "empty"):
        add(f"{name}:sound-side", False, f"tree of kind {tree.kind!r}")
        return
    forms = _forms(expr)
    if b.transform is not None:  # issues 16, 21: the tree is g = log f's (checker.transformed)
        try:
            forms, sound = transformed(b.transform, kind, forms, sound)
        except TransformError as exc:
            add(f"{name}:sound-side", False, f"transform refused: {exc}")
            return
    if getattr(b, "reduction", None) == "rotation":  # issue 16: its own reduced region
        try:
            region = rotation_reduced(region, forms)
        except RotationError as exc:
            add(f"{name}:sound-side", False, f"reduction refused: {exc}")
            return
    res = replay_tree(tree, forms, region, sound, prec=prec, refine_depth=REFINE_DEPTH)
    add(f"{name}:sound-side", res.ok, res.message or f"{res.n_leaves} leaves re-proved "
        f"({_how(res)})", time.perf_counter() - t)


def _how(res) -> str:
    """How a replay re-proved its leaves (fast directed rounding, arb, refined, contractions)."""
    text = f"{res.n_fast} by directed rounding, the rest in arb, {res.n_refined} refined"
    if res.n_contractions:
        text += (f"; {res.n_contractions} contractions ({res.n_hc4_directed} by the directed "
                 f"HC4 in {res.seconds_hc4_directed:.2f} s, {res.n_hc4_arb} by the arb HC4 in "
                 f"{res.seconds_hc4_arb:.2f} s)")
    return text


def _arb_point(prepared, witness, names):
    """The model-frame point of a file-frame witness, as exact arb balls (w - centre)."""
    c = prepared.center
    vals = {}
    for i, (px, py) in enumerate(witness["q"]):
        vals[f"q{i}x"] = arb(px) - arb(float(c[0]))
        vals[f"q{i}y"] = arb(py) - arb(float(c[1]))
    if witness.get("x") is not None:
        vals["xx"] = arb(witness["x"][0]) - arb(float(c[0]))
        vals["xy"] = arb(witness["x"][1]) - arb(float(c[1]))
    return [vals.get(n) for n in names]


def _le(x: float, b) -> bool:
    return bool(arb(x) <= b.lower())


def _ge(x: float, b) -> bool:
    return bool(arb(x) >= b.upper())


def _point_in(prepared, witness, region) -> bool:
    """A file-frame witness point is certainly in ``region`` (arb at 128 bits, exact point)."""
    old = ctx.prec
    ctx.prec = 128  # the point w - c at 128 bits too
    try:
        pt = _arb_point(prepared, witness.model_dump(), region.names)
        if any(v is None for v in pt):
            return False
        return bool(arb_code(region.symbols, [region.constraint]).ball(*pt)[0].yes)
    finally:
        ctx.prec = old


def _check_witness(name, kind, expr, b, region, prepared, add):
    side = unnum(b.lower) if kind == "sup" else unnum(b.upper)
    if b.exact_witness is not None:
        if name not in EXACT_SIDES:
            add(f"{name}:witness", False, "an exact witness on a quantity it cannot settle")
            return
        ok, msg = verify_exact_witness(prepared, region, b.exact_witness)
        weaker = side >= EXACT_SIDES[name] if kind == "inf" else side <= EXACT_SIDES[name]
        if name == RATIO:  # issue 16: sup R0 = +inf needs its ray re-proved, and the
            # point the moving-target laws evaluate R at must still be certainly in F3
            ok, msg = verify_ray(prepared, region, b.exact_witness, _numerator(prepared),
                                 floor=b.grad_floor)
            if ok and b.witness is not None and not _point_in(prepared, b.witness, region):
                ok, msg = False, "the witness point is not certainly in the region"
        add(f"{name}:witness", ok and weaker, msg)
        return
    if b.witness is None:
        ok = math.isinf(side)
        add(f"{name}:witness", ok, "no witness" + ("" if ok else " for a finite witness side"))
        return
    pt = _arb_point(prepared, b.witness.model_dump(), region.names)
    if any(v is None for v in pt):
        add(f"{name}:witness", False, "the witness does not give every coordinate")
        return
    old = ctx.prec
    ctx.prec = 128
    try:
        truth = arb_code(region.symbols, [region.constraint]).ball(*pt)[0]
        val = arb_code(region.symbols, _forms(expr)[:1]).ball(*pt)[0]
    finally:
        ctx.prec = old
    attains = _le(side, val) if kind == "sup" else _ge(side, val)
    add(f"{name}:witness", truth.yes and attains, "" if truth.yes and attains else
        ("the witness is not certainly in the region" if not truth.yes else
         f"the witness value {val} does not attain the recorded side {side!r}"))


class _Tools:
    """The checker's machinery for conditions with their own proof record (validity, NF)."""

    def __init__(self, cm, prepared, prec):
        c = cm.workspace["certification"]
        self.prepared, self.prec = prepared, prec
        self.delta, self.epsilon = c["delta"], c["epsilon"]
        goal = _goal(prepared, cm.quantities)  # issue 17: eq 51's F_d at the goal level
        self.delta = self.delta if goal is None else goal

    def _region(self, name):
        return validity_region(self.prepared, name, delta=self.delta, epsilon=self.epsilon)

    def required_emptiness(self, entry: str) -> list[str]:
        """The emptiness proofs (names) a ``holds`` of validity entry ``entry`` needs."""
        return required_emptiness(self.prepared, entry, delta=self.delta, epsilon=self.epsilon)

    def recheck_navigation(self, record) -> list[str]:
        """Re-prove a navigation-function record (:mod:`.navigation_replay`, arb,
        the checker's own printer); an empty list means verified."""
        return recheck_navigation(record, self.prepared)

    def recheck_moving_witness(self, witness) -> str:
        """Re-prove the moving-target condition's critical point (:mod:`.moving_replay`)."""
        return recheck_moving_witness(witness, self.prepared)

    def recheck_law_ray(self, record) -> str:
        """issue 16: re-prove a law's unbounded gain (:mod:`.law_ray_replay`)."""
        return recheck_law_ray(self.prepared, record, epsilon=self.epsilon)

    def moving_law_pieces(self, witness) -> list | None:
        """issue 16: ``[J, N, D2, beta']`` (:func:`~canav_verify.certificates.conditions.
        moving_target.law_pieces`) as arb balls at a file-frame witness (the exact point
        ``w - c``, 128 bits), None unless the point is certainly in F3."""
        region = quantity_region(self.prepared, F3.name, delta=self.delta, epsilon=self.epsilon)
        if region is None or not _point_in(self.prepared, witness, region):
            return None
        exprs = law_pieces(self.prepared, epsilon=exact(self.epsilon, "epsilon"))
        old = ctx.prec
        ctx.prec = 128
        try:
            pt = _arb_point(self.prepared, witness.model_dump(), region.names)
            return list(arb_code(region.symbols, exprs).ball(*pt))
        finally:
            ctx.prec = old

    def recheck_moving_off_saddle(self, record, nav_record, *, grad_floor) -> str:
        """Re-prove the moving-target bound off NF's saddle boxes
        (:mod:`.moving_off_saddle_replay`)."""
        ws = self.prepared.workspace
        return recheck_off_saddle(record, nav_record, self.prepared, kappa=ws.navigation.kappa,
                                  j_floor=self.delta if self.prepared.model.N == 1 else 0.0,
                                  grad_floor=grad_floor, epsilon=self.epsilon,
                                  delta=self.delta)

    def replay_empty(self, name, tree_d) -> Check:
        """Re-prove an emptiness tree over the region the checker builds from ``name``."""
        t = time.perf_counter()
        region = self._region(name)
        if region is None:
            return Check(name, False, "no such emptiness region")
        try:
            tree = read_tree(tree_d)
        except TreeError as exc:
            return Check(name, False, f"unreadable proof tree: {exc}")
        if tree.kind != "empty":
            return Check(name, False, f"tree of kind {tree.kind!r}, expected 'empty'")
        res = replay_tree(tree, [], region, math.nan, prec=self.prec, refine_depth=REFINE_DEPTH)
        return Check(name, res.ok, res.message or f"{res.n_leaves} leaves re-proved outside "
                     f"({_how(res)})", time.perf_counter() - t)

    def witness_in(self, label, where, w) -> Check:
        """A file-frame witness is certainly in the region named ``where`` (arb, exact point):
        in the region's root box, with its constraint certainly true."""
        region = None if where is None else self._region(where)
        if region is None:
            return Check(label, False, f"no region to re-check the witness in ({where!r})")
        old = ctx.prec
        ctx.prec = 128
        try:
            pt = _arb_point(self.prepared, w.model_dump(), region.names)
            if any(v is None for v in pt):
                return Check(label, False, "the witness does not give every coordinate of its "
                             "region")
            in_box = all(bool(arb(float(a)) <= v) and bool(v <= arb(float(b)))
                         for v, a, b in zip(pt, region.lo, region.hi, strict=True))
            truth = arb_code(region.symbols, [region.constraint]).ball(*pt)[0]
        finally:
            ctx.prec = old
        inside = in_box and truth.yes
        return Check(label, inside, f"certainly in {region.name}" if inside else
                     f"the witness is not certainly in {region.name}")


def _check_conditions(cm, prepared, add, tools=None):
    """Every condition re-checked by its own module, its findings re-derived, the verdict."""
    recorded = {c.KEY: getattr(cm.conditions, c.KEY) for c in CONDITIONS}
    ctx_ = CheckContext(prepared, cm.quantities, recorded, cm.proof, tools)
    findings = []
    for cond in CONDITIONS:
        model = recorded[cond.KEY]
        for item in recheck_condition(cond, ctx_, model):
            add(item.name, item.ok, item.message, item.seconds)
        findings += condition_findings(cond, Context(prepared, cm.quantities, recorded), model)
    _check_findings(cm.findings, findings, add)
    verdict, route = C.overall(recorded)
    add("verdict", verdict == cm.verdict and cm.certified == (verdict == HOLDS)
        and route == cm.route,
        f"recorded {cm.verdict} (certified={cm.certified}, route {cm.route}), re-derived "
        f"{verdict} (route {route})")


def _check_findings(recorded, derived, add):
    """The recorded findings are exactly the re-derived ones (none missing, none made up)."""
    want = [f.model_dump(mode="json") for f in derived]
    got = [f.model_dump(mode="json") for f in recorded]
    missing = [f for f in want if f not in got]
    extra = [f for f in got if f not in want]
    for f in missing:
        add(f"findings:{f['kind']}", False, f"missing: {f['text'][:80]!r}")
    for f in extra:
        add(f"findings:{f['kind']}", False, f"not re-derived from the certificate: "
            f"{f['text'][:80]!r}")
    if not missing and not extra:
        add("findings", want == got, f"{len(want)} finding(s) re-derived" if want == got else
            "the findings are re-derived in a different order")
