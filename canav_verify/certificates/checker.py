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

from flint import arb

from canav_verify import _input
from canav_verify.bounds.bracket import float_from_json
from canav_verify.certificates import arb_formulas as A
from canav_verify.certificates.verdicts import (
    FAILS,
    HOLDS,
    INCONCLUSIVE,
    combine,
    decide,
    lemma5_verdict,
)
from canav_verify.errors import CanavError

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
    return _input.load_certificate(path)  # the one input boundary (issue 19)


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
    _check_validity_proofs(data, prepared, prec, add)
    _check_conditions(data, prepared, add)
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


def _check_validity_proofs(data, prepared, prec, add):
    from canav_verify.bounds.proof import ProofTree
    from canav_verify.bounds.replay import replay
    from canav_verify.certificates.validity import emptiness_regions

    c = data["workspace"]["certification"]
    regions = emptiness_regions(prepared, delta=c["delta"], epsilon=c["epsilon"])
    for name, tree_d in data["proof"].items():
        if not name.startswith("validity:"):
            continue
        t = time.perf_counter()
        if name not in regions:
            add(name, False, "no such emptiness region")
            continue
        tree = ProofTree.from_dict(tree_d)
        if tree.kind != "empty":
            add(name, False, f"tree of kind {tree.kind!r}, expected 'empty'")
            continue
        res = replay(tree, None, regions[name], prec=prec, refine_depth=REFINE_DEPTH)
        add(name, res.ok, res.message or f"{res.n_leaves} leaves re-proved outside",
            time.perf_counter() - t)
    _check_validity_witnesses(data, prepared, add)


def _check_validity_witnesses(data, prepared, add):
    """Each validity witness is certainly in the region it is recorded for (arb, exact point).

    The region is rebuilt from the entry's ``witness_region`` name; the point is the file-frame
    witness minus the workspace centre, in arb; it must lie in the region's root box and its
    constraint must be certainly true there (an entry with a witness but no region fails).
    """
    from flint import arb, ctx

    from canav_verify.certificates.validity import witness_region
    from canav_verify.intervals.arb_printer import arb_truth_lambdify

    c = data["workspace"]["certification"]
    for name, e in data["conditions"]["validity"]["entries"].items():
        w = e.get("witness")
        if w is None:
            continue
        label = f"validity:{name}:witness"
        where = e.get("witness_region")
        region = None if where is None else witness_region(prepared, where, delta=c["delta"],
                                                          epsilon=c["epsilon"])
        if region is None:
            add(label, False, f"no region to re-check the witness in ({where!r})")
            continue
        old = ctx.prec
        ctx.prec = 128
        try:
            pt = _arb_point(prepared, w, region.names)
            if any(v is None for v in pt):
                add(label, False, "the witness does not give every coordinate of its region")
                continue
            in_box = all(bool(arb(float(a)) <= v) and bool(v <= arb(float(b)))
                         for v, a, b in zip(pt, region.lo, region.hi, strict=True))
            truth = arb_truth_lambdify(region.symbols, [region.constraint])(*pt)[0]
        finally:
            ctx.prec = old
        inside = in_box and getattr(truth, "yes", truth) is True
        add(label, inside, f"certainly in {region.name}" if inside else
            f"the witness is not certainly in {region.name}")


def _sigma_bracket_ok(Phi, claimed) -> bool:
    """Exact rational check that ``claimed`` brackets the largest singular value of ``Phi``.

    ``sigma^2 = (s + sqrt(D)) / 2`` with ``s`` the sum of squared entries and
    ``D = s^2 - 4 det^2``; ``c <= sigma`` iff ``2c^2 - s <= sqrt(D)``, decided by squaring when
    both sides are non-negative. (Exact, so a true value that is itself a double is handled.)
    """
    from fractions import Fraction

    (a, b), (c, d) = ((Fraction(v) for v in row) for row in Phi)
    s = a * a + b * b + c * c + d * d
    det = a * d - b * c
    D = s * s - 4 * det * det

    def le_sigma(x: float) -> bool:  # x <= sigma
        if x <= 0:
            return True
        t = 2 * Fraction(x) ** 2 - s
        return t <= 0 or t * t <= D

    def ge_sigma(x: float) -> bool:  # x >= sigma
        if x == math.inf:
            return True
        if x < 0:
            return False
        t = 2 * Fraction(x) ** 2 - s
        return t >= 0 and t * t >= D

    lo, hi = claimed
    return le_sigma(lo) and ge_sigma(hi)


def _bracket(d) -> tuple[float, float]:
    return (_f(d["lower"]), _f(d["upper"]))


def _check_conditions(data, prepared, add):
    ws = prepared.workspace
    m = prepared.model
    N, Mp = m.N, m.spec.n_obstacles
    R, r_s = float(m.spec.R), float(m.spec.r_s)
    Q = data["quantities"]
    C = data["conditions"]
    nav, cert = ws.navigation, ws.certification

    # Lemma 1
    l1 = C["lemma1"]
    if N >= 2:
        for key, qname in (("L", "inf_h_printed"), ("L_active", "inf_h_active")):
            h = _bracket(Q[qname])
            lo, hi = A.arb_L(*h, n_robots=N, R=R, r_s=r_s)
            got = _bracket(l1[key])
            add(f"lemma1:{key}", _lo_ok(got[0], lo if lo is not None else 0.0)
                and _hi_ok(got[1], hi), f"recorded [{got[0]!r}, {got[1]!r}]")
        v = decide((ws.objective.nu,) * 2, ">", _bracket(l1["L_active"])).verdict
        vp = decide((ws.objective.nu,) * 2, ">", _bracket(l1["L"])).verdict
        add("lemma1:verdict", v == l1["verdict"] and vp == l1["verdict_printed"],
            f"recorded {l1['verdict']}/{l1['verdict_printed']}, re-derived {v}/{vp}")
    else:
        add("lemma1:verdict", l1["verdict"] == HOLDS, "N = 1: vacuous")

    # Lemma 4
    l4 = C["lemma4"]
    sJ, ig, sr, r32 = (_bracket(Q[k]) for k in ("sup_J", "inf_grad_J",
                                                   "sup_grad_beta_over_beta", "sup_ratio_eq32"))
    lo33, hi33 = A.arb_T_product(sJ, ig, sr)
    e35 = A.arb_eq35(R=R, n_robots=N, n_obstacles=Mp, epsilon=cert.epsilon)
    lo36, hi36 = A.arb_T_product(sJ, ig, (e35, e35))
    T33, T36, T32 = _bracket(l4["T_eq33"]), _bracket(l4["T_eq36"]), _bracket(l4["T_eq32"])
    add("lemma4:T_eq33", _lo_ok(T33[0], lo33 if lo33 is not None else 0.0) and
        _hi_ok(T33[1], hi33), f"recorded {T33}")
    add("lemma4:T_eq36", _lo_ok(T36[0], lo36 if lo36 is not None else 0.0) and
        _hi_ok(T36[1], hi36), f"recorded {T36}")
    hi32 = min(r32[1], T33[1], T36[1])
    add("lemma4:T_eq32", T32[0] <= r32[0] and T32[1] >= hi32, f"recorded {T32}")
    v4 = decide((nav.kappa,) * 2, ">", T32).verdict
    add("lemma4:verdict", v4 == l4["verdict"], f"recorded {l4['verdict']}, re-derived {v4}")

    # Lemma 5
    l5 = C["lemma5"]
    reg = ws.target.region
    tc = prepared.to_centred(reg.center)
    obstacles = [(float(o[0]), float(o[1]), float(o[2])) for o in m.spec.obstacles]
    es = A.arb_eps_s(obstacles=obstacles, robot_radii=[float(r) for r in m.spec.robot_radii],
                     r_s=r_s, region_center=(float(tc[0]), float(tc[1])),
                     region_radius=reg.radius)
    got = _bracket(l5["eps_s"])
    if es is None:
        add("lemma5:eps_s", got == (math.inf, math.inf), f"recorded {got}")
    else:
        add("lemma5:eps_s", _lo_ok(got[0], es) and _hi_ok(got[1], es), f"recorded {got}")
    eij = [_bracket(b)[0] for name, b in Q.items() if name.startswith("inf_eps_ij:")]
    v5, e1 = lemma5_verdict(cert.epsilon, got, eij, obstacles=bool(obstacles))
    if e1 is not None:
        rec = l5.get("eps_1_lower")
        add("lemma5:eps_1", rec is not None and _f(rec) == e1,
            f"recorded {rec}, re-derived {e1}")
    add("lemma5:verdict", v5 == l5["verdict"], f"recorded {l5['verdict']}, re-derived {v5}")

    # Lemma 6
    l6 = C["lemma6"]
    got_sig = _bracket(l6["sigma_max_Phi"])
    ok_sig = _sigma_bracket_ok(ws.target.Phi, got_sig)
    add("lemma6:sigma_max_Phi", ok_sig, f"recorded {got_sig}")
    ib, sb, sx = (_bracket(Q[k]) for k in ("inf_beta_grad_J", "sup_beta",
                                              "sup_beta_grad_x_J_norm_x"))
    lS = _bracket(l6["log10_S"])
    s_lo = A.arb_log10_S(ib[0], T32[1], sJ[1], sb[1], sx[1], nav.kappa)
    s_hi = A.arb_log10_S(ib[1], T32[0], sJ[0], sb[0], sx[0], nav.kappa)
    ok_lo = lS[0] == -math.inf or (s_lo is not None and _lo_ok(lS[0], s_lo))
    ok_hi = lS[1] == math.inf or (s_hi is not None and _hi_ok(lS[1], s_hi))
    add("lemma6:log10_S", ok_lo and ok_hi, f"recorded {lS}")
    if got_sig[1] == 0.0:
        v6 = HOLDS if lS[0] > -math.inf else FAILS if lS[1] == -math.inf else INCONCLUSIVE
    else:
        lsig = (math.log10(got_sig[0]) if got_sig[0] > 0 else -math.inf, math.log10(got_sig[1]))
        lsig = (math.nextafter(lsig[0], -math.inf), math.nextafter(lsig[1], math.inf))
        mu = nav.log10_mu_value
        rhs = (math.nextafter(mu + lS[0], -math.inf), math.nextafter(mu + lS[1], math.inf))
        v6 = decide(lsig, "<", rhs).verdict
    add("lemma6:verdict", v6 == l6["verdict"], f"recorded {l6['verdict']}, re-derived {v6}")

    # Validity and overall
    val = C["validity"]
    vv = combine(e["verdict"] for e in val["entries"].values())
    add("validity:verdict", vv == val["verdict"], f"recorded {val['verdict']}, re-derived {vv}")
    overall = combine(C[k]["verdict"] for k in ("lemma1", "lemma4", "lemma5", "lemma6",
                                                 "validity"))
    add("verdict", overall == data["verdict"] and data["certified"] == (overall == HOLDS),
        f"recorded {data['verdict']} (certified={data['certified']}), re-derived {overall}")
