"""The independent checker: re-verify a certificate in a different arithmetic.

``check_certificate`` accepts a certificate only when

1. it validates against the certificate schema;
2. the echoed workspace validates and the channel step reproduces the recorded effective
   workspace exactly;
3. every sound side of every bracket is re-proved: its bisection tree is replayed leaf by leaf in
   arb ball arithmetic (python-flint) from the same SymPy model (``canav_verify.bounds.replay``),
   and a finite sound side without a tree is rejected;
4. every witness lies in its region and attains its witness side, re-evaluated in arb;
5. the derived bounds L, T, S, eps_s and sigma_max(Phi) are re-derived in arb from the brackets
   (:mod:`canav_verify.certificates.arb_formulas`), and each recorded side is at least as
   conservative as the rigorous value;
6. every verdict follows from the recorded brackets, and the overall verdict from the
   conditions.

Any item that fails is reported by name; the certificate is rejected.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from flint import arb, ctx

from canav_verify.bounds.bracket import float_from_json
from canav_verify.bounds.proof import ProofTree
from canav_verify.bounds.replay import replay
from canav_verify.certificates import arb_formulas as A
from canav_verify.certificates.conditions import CONDITIONS, Check, CheckContext, Context, overall
from canav_verify.certificates.schema import CertificateModel
from canav_verify.certificates.validity import emptiness_regions, witness_region
from canav_verify.certificates.verdicts import HOLDS
from canav_verify.errors import CanavError
from canav_verify.intervals.arb_printer import arb_truth_lambdify

__all__ = ["CheckItem", "CheckReport", "check_certificate", "load_certificate"]

REFINE_DEPTH = 10
"""Levels of extra bisection the replay may spend on a leaf whose arb enclosure is looser than
the engine's (ball and interval enclosures differ); it never lets a false claim pass."""


@dataclass(frozen=True)
class CheckItem:
    """One check: what was checked, whether it passed, and why."""

    name: str
    ok: bool
    message: str = ""
    seconds: float = 0.0


@dataclass(frozen=True)
class CheckReport:
    """Outcome of :func:`check_certificate`.

    Attributes
    ----------
    ok : bool
        True when every item passed.
    items : tuple of CheckItem
    seconds : float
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
    """Read a ``certificate.json``; bad JSON raises :class:`CanavError` (exit 2 at the CLI)."""
    p = Path(path)
    try:
        return json.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise CanavError(f"certificate: cannot read {str(p)!r}: {exc.strerror or exc}") from None
    except json.JSONDecodeError as exc:
        raise CanavError(f"certificate: {str(p)!r} is not valid JSON: {exc}") from None


def _f(v) -> float:
    return float_from_json(v)


def _lo_ok(claimed: float, rigorous) -> bool:
    """The claimed lower side is <= the rigorous value (a ball, a float, or None = -inf)."""
    if claimed == -math.inf:
        return True
    if rigorous is None:
        return False
    if isinstance(rigorous, float):
        return claimed <= rigorous
    return A.ball_le(claimed, rigorous)


def _hi_ok(claimed: float, rigorous) -> bool:
    """The claimed upper side is >= the rigorous value (None = +inf)."""
    if claimed == math.inf:
        return True
    if rigorous is None:
        return False
    if isinstance(rigorous, float):
        return claimed >= rigorous
    return A.ball_ge(claimed, rigorous)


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

    from pydantic import ValidationError

    from canav_verify.certificates.schema import CertificateModel

    try:
        CertificateModel.model_validate(data)
    except ValidationError as exc:
        err = exc.errors(include_url=False)[0]
        loc = ".".join(str(p) for p in err["loc"])
        add("schema", False, f"{loc}: {err['msg']}")
        return CheckReport(tuple(items), time.perf_counter() - t0)
    add("schema", True)

    from canav_verify.pipeline import prepare
    from canav_verify.workspace import Workspace

    try:
        ws = Workspace.from_dict(data["workspace"])
        prepared = prepare(ws)
    except CanavError as exc:
        add("workspace", False, str(exc))
        return CheckReport(tuple(items), time.perf_counter() - t0)
    eff = json.loads(json.dumps(prepared.effective.to_dict()))
    add("effective_workspace", eff == data["effective_workspace"],
        "" if eff == data["effective_workspace"] else "the channel step does not reproduce the "
        "recorded effective workspace")

    _check_quantities(data, prepared, prec, add, report)
    _check_conditions(data, prepared, add, _Tools(data, prepared, prec))
    return CheckReport(tuple(items), time.perf_counter() - t0)


def _check_quantities(data, prepared, prec, add, report):
    from canav_verify.bounds.proof import ProofTree
    from canav_verify.bounds.replay import replay
    from canav_verify.certificates.quantities import paper_quantities
    from canav_verify.symbolic.spec import exact

    c = data["workspace"]["certification"]
    specs = {s.name: s for s in paper_quantities(
        prepared, delta=exact(c["delta"], "delta"), epsilon=exact(c["epsilon"], "epsilon"))}
    Q = data["quantities"]
    missing = sorted(set(specs) - set(Q))
    extra = sorted(set(Q) - set(specs))
    add("quantities:names", not missing and not extra,
        f"missing {missing}, unexpected {extra}" if missing or extra else "")
    n = len(Q)
    for k, (name, b) in enumerate(Q.items()):
        if name not in specs:
            continue
        report(name, k / max(n, 1))
        spec = specs[name]
        if b["kind"] != spec.kind:
            add(f"{name}:kind", False, f"recorded {b['kind']!r}, expected {spec.kind!r}")
            continue
        floor = b.get("grad_floor")
        if spec.uses_floor and floor is not None:
            g = Q.get("inf_grad_J")
            ok = g is not None and _f(g["lower"]) >= floor and "inf_grad_J" in data["proof"]
            add(f"{name}:grad_floor", ok, "" if ok else
                "the floor of ||grad J|| is not backed by a proved inf_grad_J")
        elif floor is not None:
            add(f"{name}:grad_floor", False, "a floor on a quantity that takes none")
            continue
        expr = spec.expression(floor)
        lo, hi = _f(b["lower"]), _f(b["upper"])
        sound = hi if spec.kind == "sup" else lo
        t = time.perf_counter()
        if math.isinf(sound):
            add(f"{name}:sound-side", True, "infinite (nothing to prove)")
        elif name not in data["proof"]:
            add(f"{name}:sound-side", False, "a finite sound side without a proof tree")
        else:
            try:
                tree = ProofTree.from_dict(data["proof"][name])
            except CanavError as exc:
                add(f"{name}:sound-side", False, f"unreadable proof tree: {exc}")
                continue
            if tree.kind not in (spec.kind, "empty"):
                add(f"{name}:sound-side", False, f"tree of kind {tree.kind!r}")
                continue
            res = replay(tree, expr if tree.kind != "empty" else None, spec.region, sound,
                         prec=prec, refine_depth=REFINE_DEPTH)
            add(f"{name}:sound-side", res.ok,
                res.message or f"{res.n_leaves} leaves re-proved in arb ({res.n_refined} "
                "refined)", time.perf_counter() - t)
        _check_witness(name, spec, expr, b, prepared, add)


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


EXACT_SIDES = {"inf_grad_J": 0.0, "inf_beta_grad_J": 0.0, "sup_ratio_eq32": math.inf}


def _check_witness(name, spec, expr, b, prepared, add):
    from flint import ctx

    from canav_verify.intervals.arb_printer import arb_lambdify, arb_truth_lambdify

    w = b.get("witness")
    side = _f(b["lower"]) if spec.kind == "sup" else _f(b["upper"])
    if b.get("exact_witness") is not None:
        from canav_verify.certificates.critical import verify_collinear

        if name not in EXACT_SIDES:
            add(f"{name}:witness", False, "an exact witness on a quantity it cannot settle")
            return
        ok, msg = verify_collinear(prepared, spec.region, b["exact_witness"])
        weaker = side >= EXACT_SIDES[name] if spec.kind == "inf" else side <= EXACT_SIDES[name]
        add(f"{name}:witness", ok and weaker, msg if ok else msg)
        return
    if w is None:
        ok = math.isinf(side)
        add(f"{name}:witness", ok, "no witness" + ("" if ok else " for a finite witness side"))
        return
    region = spec.region
    pt = _arb_point(prepared, w, region.names)
    if any(v is None for v in pt):
        add(f"{name}:witness", False, "the witness does not give every coordinate")
        return
    old = ctx.prec
    ctx.prec = 128
    try:
        truth = arb_truth_lambdify(region.symbols, [region.constraint])(*pt)[0]
        val = arb_lambdify(region.symbols, [expr])(*pt)[0]
    finally:
        ctx.prec = old
    inside = truth is True or getattr(truth, "yes", truth) is True
    attains = A.ball_le(side, val) if spec.kind == "sup" else A.ball_ge(side, val)
    add(f"{name}:witness", inside and attains,
        "" if inside and attains else
        ("the witness is not certainly in the region" if not inside else
         f"the witness value {val} does not attain the recorded side {side!r}"))


class _Tools:
    """The checker's machinery for conditions with their own proof record."""

    def __init__(self, data, prepared, prec):
        c = data["workspace"]["certification"]
        self.prepared, self.prec = prepared, prec
        self.delta, self.epsilon = c["delta"], c["epsilon"]
        self.regions = emptiness_regions(prepared, delta=self.delta, epsilon=self.epsilon)

    def replay_empty(self, name, tree_d):
        """Re-prove an emptiness tree over the region named ``name``."""
        t = time.perf_counter()
        if name not in self.regions:
            return Check(name, False, "no such emptiness region")
        try:
            tree = ProofTree.from_dict(tree_d)
        except CanavError as exc:
            return Check(name, False, f"unreadable proof tree: {exc}")
        if tree.kind != "empty":
            return Check(name, False, f"tree of kind {tree.kind!r}, expected 'empty'")
        res = replay(tree, None, self.regions[name], prec=self.prec, refine_depth=REFINE_DEPTH)
        return Check(name, res.ok, res.message or f"{res.n_leaves} leaves re-proved outside",
                     time.perf_counter() - t)

    def witness_in(self, label, where, w):
        """A file-frame witness is certainly in the region named ``where`` (arb, exact point).

        The point is the file-frame witness minus the workspace centre, in arb; it must lie in
        the region's root box and its constraint must be certainly true there.
        """
        region = None if where is None else witness_region(
            self.prepared, where, delta=self.delta, epsilon=self.epsilon)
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
            truth = arb_truth_lambdify(region.symbols, [region.constraint])(*pt)[0]
        finally:
            ctx.prec = old
        inside = in_box and getattr(truth, "yes", truth) is True
        return Check(label, inside, f"certainly in {region.name}" if inside else
                     f"the witness is not certainly in {region.name}")


def _check_conditions(data, prepared, add, tools=None):
    """Every condition re-checked by its own module, its findings re-derived, the verdict."""
    cm = CertificateModel.model_validate(data)
    recorded = {c.KEY: getattr(cm.conditions, c.KEY) for c in CONDITIONS}
    ctx = CheckContext(prepared, cm.quantities, recorded, cm.proof, tools)
    findings = []
    for cond in CONDITIONS:
        model = recorded[cond.KEY]
        for item in cond.recheck(ctx, model):
            add(item.name, item.ok, item.message, item.seconds)
        findings += cond.findings(Context(prepared, cm.quantities, recorded), model)
    _check_findings(cm.findings, findings, add)
    verdict, route = overall(recorded)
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
