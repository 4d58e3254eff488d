"""Issue 18, item 2: the moving-target bound on F3 minus the navigation record's saddle boxes,
its re-proof by the checker, and tampering."""

from __future__ import annotations

import base64
import copy
import json
import math
from pathlib import Path
from types import SimpleNamespace

import mpmath
import numpy as np
import pytest
import sympy as sp

from canav_verify.certificates.conditions import moving_off_saddle as OS
from canav_verify.certificates.conditions import moving_target as MT
from canav_verify.certificates.conditions import moving_witness as MW
from canav_verify.certificates.conditions._base import CheckContext, Context
from canav_verify.certificates.conditions.moving_witness import prove
from canav_verify.certificates.schema import CertificateModel
from canav_verify.checker import moving_off_saddle_replay as RP
from canav_verify.checker.navigation_replay import _Ball, _Checker, _Ends
from canav_verify.errors import ArgumentError
from canav_verify.navigation.nf_region import navigation_region
from canav_verify.navigation.prover import prove_navigation
from canav_verify.navigation.record import (
    NO_CRITICAL,
    NO_CRITICAL_HC4,
    RADIAL,
    SADDLES,
    NavigationTree,
)
from canav_verify.pipeline import prepare
from canav_verify.report.contents import _laws_table, _moving_target_lines
from canav_verify.scenarios import load_scenario
from canav_verify.simulate.movingcheck import _in_boxes, excluded_boxes, moving_check
from canav_verify.workspace import Workspace

ROOT = Path(__file__).resolve().parents[1]
ONE = "ref-one-robot-certified-moving"


def _load(name):
    p = prepare(load_scenario(name))
    cert = json.loads((ROOT / "certificates" / name / "certificate.json").read_text())
    return p, cert


def _kw(p, cert):
    c = p.workspace.certification
    return dict(j_floor=MT.J_floor(p, c.delta), delta=c.delta, epsilon=c.epsilon,
                grad_floor=float(cert["quantities"]["inf_grad_J"]["lower"]))


@pytest.fixture(scope="module")
def one():
    """ref-one-robot-certified-moving's committed NF record (no saddle box), a short
    refinement."""
    p, cert = _load(ONE)
    nav = cert["proof"]["navigation"]
    kw = _kw(p, cert)
    rec, summ, w = OS.off_saddle(p, nav, budget_s=60.0, max_boxes=13_000, **kw)
    return p, cert, nav, kw, rec, summ, w


def _recheck(p, nav, kw, rec):
    return RP.recheck_off_saddle(rec, nav, p, kappa=p.workspace.navigation.kappa, **kw)


def _b64(a, dtype):
    return base64.b64encode(np.ascontiguousarray(a, dtype=dtype).tobytes()).decode()


def test_record_reproves_and_lists_every_no_critical_leaf(one):
    p, cert, nav, kw, rec, summ, _ = one
    assert _recheck(p, nav, kw, rec) == ""
    tree = NavigationTree.from_dict(nav["tree"])
    want = np.flatnonzero(np.isin(tree.claims, (NO_CRITICAL, RADIAL, NO_CRITICAL_HC4)))
    assert summ["leaves"] == want.size and summ["boxes"] >= want.size
    assert summ["refined_leaves"] > 0  # the refinement ran
    assert 0 <= summ["sup_R_lower"] <= summ["sup_R_upper"] < math.inf


def test_sound_side_above_R_at_points_of_the_region(one):
    """Independently of the interval code: R = J N / ||grad J - (J/kappa) grad log beta'||^2
    by SymPy at 30 digits at random points of the listed leaves that lie in F3 (with the target
    in its disc) never exceeds the sound side."""
    p, cert, nav, kw, rec, summ, _ = one
    m, ws = p.model, p.workspace
    c = ws.certification
    tree = NavigationTree.from_dict(nav["tree"])
    lo, hi, _ = tree.boxes()
    leaves = np.flatnonzero(np.isin(tree.claims, (NO_CRITICAL, RADIAL, NO_CRITICAL_HC4)))
    k = sp.Rational(repr(ws.navigation.kappa))
    off = [sp.Rational(repr(float(v))) for v in p.dynamics_offset]
    Phi = [[sp.Rational(repr(float(v))) for v in row] for row in ws.target.Phi]
    xt = [m.x[0] + off[0], m.x[1] + off[1]]
    N = sum(sp.diff(m.J, m.x[r]) * (Phi[r][0] * xt[0] + Phi[r][1] * xt[1]) for r in range(2))
    D = [sp.diff(m.J, s) - m.J / k * sp.diff(m.beta, s) / m.beta for s in m.q]
    f = sp.lambdify([*m.q, *m.x], m.J * N / sum(d**2 for d in D), modules="mpmath")
    reg = navigation_region(p, delta=c.delta)
    J = sp.lambdify([*m.q, *m.x], m.J, modules="mpmath")
    betas = [sp.lambdify([*m.q, *m.x], b, modules="mpmath") for b in m.beta_terms.values()]
    rng = np.random.default_rng(1)
    seen = 0
    with mpmath.workdps(30):
        for k in rng.choice(leaves, 60, replace=False):
            z = lo[k] + rng.random(lo.shape[1]) * (hi[k] - lo[k])
            dx = z[-2:] - np.asarray(reg.disc_center)
            if (float(J(*z)) < c.delta or min(float(b(*z)) for b in betas) < c.epsilon
                    or dx @ dx > (ws.target.region.radius * 0.999) ** 2):
                continue
            seen += 1
            assert float(f(*z)) <= summ["sup_R_upper"]
    assert seen >= 10


def test_tampering_is_rejected(one):
    p, cert, nav, kw, rec, summ, _ = one
    lb = np.frombuffer(base64.b64decode(rec["leaf_bounds"]), "<f8").copy()
    top = int(np.argmax(lb))
    # a leaf's bound lowered (the record's own sup lowered with it)
    low = lb.copy()
    low[top] = lb[top] / 2
    bad = dict(rec, leaf_bounds=_b64(low, "<f8"), sup_R_upper=float(low.max()))
    assert "not re-proved" in _recheck(p, nav, kw, bad)
    # the sup below a leaf's bound
    assert "below a leaf" in _recheck(p, nav, kw, dict(rec, sup_R_upper=lb.max() / 2))
    # a sub-box dropped: the last split of a refined leaf removed
    r0 = rec["refined"][0]
    sp_ = np.frombuffer(base64.b64decode(r0["split_parent"]), "<i4")
    sd = np.frombuffer(base64.b64decode(r0["split_dim"]), "u1")
    cut = dict(r0, split_parent=_b64(sp_[:-1], "<i4"), split_dim=_b64(sd[:-1], "u1"))
    bad = dict(rec, refined=[cut, *rec["refined"][1:]])
    assert "a sub-box dropped" in _recheck(p, nav, kw, bad)
    # a box that meets F3 declared as missing it, and a forged zero vector
    kinds = np.frombuffer(base64.b64decode(rec["kinds"]), "i1").copy()
    v = int(np.flatnonzero(kinds == OS.VECTOR)[0])
    k2 = kinds.copy()
    k2[v] = OS.TRIANGLE
    assert _recheck(p, nav, kw, dict(rec, kinds=_b64(k2, "i1"))) != ""  # vector count
    # every box that meets F3 claimed by a zero vector: the boxes where J N > 0 (the sup is
    # positive, so there are some) have no proved lower bound of ||F|| any more
    assert summ["sup_R_upper"] > 0
    k3 = np.where(kinds == OS.MISS, OS.MISS, OS.VECTOR).astype(np.int8)
    zeros = np.zeros(int(np.count_nonzero(k3 == OS.VECTOR)) * p.workspace.n_robots * 2,
                     dtype="<f2")
    forged = dict(rec, kinds=_b64(k3, "i1"), vectors=_b64(zeros, "<f2"),
                  radial=_b64(np.zeros(0, dtype=np.int8), "i1"))
    assert "not re-proved" in _recheck(p, nav, kw, forged)
    assert "malformed" in _recheck(p, nav, kw, {k: v for k, v in rec.items() if k != "kinds"})


def test_a_saddle_leaf_listed_as_off_saddle_is_rejected():
    """paper-fig2's NF record closes 106 boxes with its saddle claim: one of them in place of a
    no-critical-point leaf is rejected before any bound is evaluated."""
    p, cert = _load("paper-fig2")
    nav = cert["proof"]["navigation"]
    tree = NavigationTree.from_dict(nav["tree"])
    leaves = np.flatnonzero((tree.claims == NO_CRITICAL) | (tree.claims == RADIAL))
    sad = int(np.flatnonzero(np.isin(tree.claims, SADDLES))[0])
    forged = leaves.copy()
    forged[0] = sad
    forged.sort()
    rec = {"format": OS.FORMAT, "leaves": _b64(forged, "<i4")}
    why = _recheck(p, nav, _kw(p, cert), rec)
    assert "not no-critical-point leaves" in why and str(sad) in why


def test_arb_agrees_on_a_few_boxes(one):
    """The arb path (used where directed rounding does not prove a box) re-proves recorded
    bounds and rejects one below the box's own bound."""
    p, cert, nav, kw, rec, summ, _ = one
    tree = NavigationTree.from_dict(nav["tree"])
    leaves = np.frombuffer(base64.b64decode(rec["leaves"]), "<i4").astype(np.int64)
    blo, bhi, own = RP._boxes(tree, leaves, rec["refined"])
    kinds = np.frombuffer(base64.b64decode(rec["kinds"]), "i1").astype(np.int64)
    vec = np.frombuffer(base64.b64decode(rec["vectors"]), "<f2").astype(float).reshape(-1, 2)
    U = np.zeros((kinds.size, 2))
    U[kinds == OS.VECTOR] = vec
    lb = np.frombuffer(base64.b64decode(rec["leaf_bounds"]), "<f8")
    ch = _Checker(navigation_region(p, delta=kw["delta"]))
    R = RP._Replay(p, ch, kappa=p.workspace.navigation.kappa, j_floor=kw["j_floor"],
                   grad_floor=kw["grad_floor"], epsilon=kw["epsilon"])
    top = int(np.argmax(lb))  # the leaf of the largest bound: one of its boxes attains it
    boxes = np.flatnonzero(own == top)[:40]
    assert lb[top] > 0
    S = np.zeros(kinds.size, dtype=np.int64)
    S[kinds == OS.RADIAL_BOX] = np.frombuffer(base64.b64decode(rec["radial"]), "i1")

    def arb_ok(i, lim):
        return any(RP._arb_one(R, ch, A, blo[i], bhi[i], int(kinds[i]), U[i], int(S[i]), lim)
                   for A in (_Ball, _Ends))

    assert all(arb_ok(i, lb[top]) for i in boxes)
    assert not all(arb_ok(i, lb[top] * 0.5) for i in boxes)


def test_condition_entry_is_reported_and_rechecked(one, monkeypatch):
    """derive reports it beside the condition on all of F3 (the verdict unchanged); the checker
    re-proves it; a law's recorded gain lowered is rejected."""
    p, cert, nav, kw, rec, summ, _ = one
    monkeypatch.setattr(MW, "off_saddle", lambda *a, **k: (copy.deepcopy(rec), summ, one[6]))
    c = p.workspace.certification
    navrec = SimpleNamespace(critical_points=cert["conditions"]["navigation"]["critical_points"],
                             record=nav)
    br = {k: (float(v["lower"]), float(v["upper"])) for k, v in cert["quantities"].items()}
    own = prove(p, delta=c.delta, epsilon=c.epsilon, budget_s=0.0, seed=0,
                records={"navigation": navrec}, brackets=br)
    assert set(own.records) == {MT.OFF_SADDLE_KEY} and OS.KEY == MT.OFF_SADDLE_KEY
    cm = CertificateModel.model_validate(cert)
    conds = {k: getattr(cm.conditions, k) for k in ("lemma4", "navigation")}
    m = MT.derive(Context(p, cm.quantities, conds, own)).model
    assert m.verdict == cert["conditions"]["moving_target"]["verdict"]
    off = m.off_saddle
    assert "not a convergence theorem" in off["statement"] and "does not make" in off["statement"]
    lo, hi = (float(off["sup_R"][k]) for k in ("lower", "upper"))
    assert 0 < lo <= hi
    proof = {**cm.proof, **own.records}
    tools = SimpleNamespace(recheck_moving_off_saddle=lambda r, n, grad_floor: RP.
                            recheck_off_saddle(r, n, p, kappa=p.workspace.navigation.kappa,
                                               **dict(kw, grad_floor=grad_floor)))
    ctx = CheckContext(p, cm.quantities, conds, proof, tools)
    assert all(ch.ok for ch in MT._recheck_off_saddle(ctx, m))
    laws = copy.deepcopy(off["laws"])
    psi = laws["psi"]["log10_mu_min"]
    psi_lo, psi_hi = float(psi["lower"]), float(psi["upper"])
    psi["upper"] = (psi_lo + psi_hi) / 2  # lowered, still above the witness side
    bad = m.model_copy(update={"off_saddle": dict(off, laws=laws)})
    assert not all(ch.ok for ch in MT._recheck_off_saddle(ctx, bad))
    psi["upper"] = psi_lo - 0.5  # below its own lower side: a failed check, not an error
    bad = m.model_copy(update={"off_saddle": dict(off, laws=laws)})
    assert not all(ch.ok for ch in MT._recheck_off_saddle(ctx, bad))
    bad = m.model_copy(update={"off_saddle": dict(off, sup_R=dict(off["sup_R"], upper=hi / 2))})
    assert not all(ch.ok for ch in MT._recheck_off_saddle(ctx, bad))
    # a floor of ||grad J|| above the proved inf_grad_J is refused before any replay
    forged = {**proof, MT.OFF_SADDLE_KEY: dict(own.records[MT.OFF_SADDLE_KEY], grad_floor=1e9)}
    checks = MT._recheck_off_saddle(CheckContext(p, cm.quantities, conds, forged, tools), m)
    assert "above the proved inf_grad_J" in checks[0].message and not checks[0].ok
    # the report shows the off-saddle gains beside the whole-F3 ones
    table = _laws_table(m)
    assert table[0][-2] == "log10 μ_min off NF's saddle boxes" and len({len(r) for r in table}) == 1
    lines = [v.label for v in _moving_target_lines(m)]
    assert "excluded boxes (saddle, undecided)" in lines
    # the simulator at the off-saddle gain: psi decreases off the excluded boxes (short runs)
    d = copy.deepcopy(cert)
    d["conditions"]["moving_target"] = m.model_dump(mode="json")
    d["proof"].update(own.records)
    mc = moving_check(p.workspace, d, runs=2, seed=0, law="psi", t_final=4.0,
                      region="off_saddle")
    psi_hi = float(off["laws"]["psi"]["log10_mu_min"]["upper"])
    assert mc.region == "off_saddle" and mc.log10_mu == psi_hi
    assert mc.decrease.samples > 0 and mc.decrease.contradictions == 0
    assert mc.decrease.max_psi_dot < 0


def test_excluded_boxes_of_the_simulator_check():
    """paper-fig2: a point at a saddle box's centre is excluded, one at a no-critical-point
    leaf's centre is not; an unknown region is refused."""
    _, cert = _load("paper-fig2")
    tree = NavigationTree.from_dict(cert["proof"]["navigation"]["tree"])
    lo, hi, _ = tree.boxes()
    ex = excluded_boxes(cert)
    assert ex[0].shape[0] == int(np.isin(tree.claims, SADDLES).sum())
    s = int(np.flatnonzero(np.isin(tree.claims, SADDLES))[0])
    n = int(np.flatnonzero(tree.claims == NO_CRITICAL)[0])
    Z = np.stack([(lo[s] + hi[s]) / 2, (lo[n] + hi[n]) / 2])
    assert _in_boxes(Z, ex).tolist() == [True, False]
    with pytest.raises(ArgumentError, match="region"):
        moving_check(Workspace.from_dict(cert["workspace"]), cert, region="F4")


def test_not_for_eq_51():
    """The communication-noise receiver's J is not C1: no off-saddle bound is computed, and a
    recorded one is refused by the re-check."""
    p = prepare(load_scenario("paper-fig4"))
    assert MW._off_saddle(p, {"tree": {"format": "any"}}, {}, delta=1.0, epsilon=1.0,
                          seed=0) == (None, {})
    model = SimpleNamespace(off_saddle={"sup_R": {"lower": 0.0, "upper": 1.0}})
    checks = MT._recheck_off_saddle(CheckContext(p, {}, {}, {}, None), model)
    assert [c.ok for c in checks] == [False] and "eq 51" in checks[0].message


def test_an_unbounded_sup_is_recorded_as_inf_and_re_checks(one):
    """JSON has no infinity: an unbounded sound side is the string "inf" (a null, which the
    writer made of a float infinity, is a malformed record)."""
    p, cert, nav, kw, rec, summ, _ = one
    assert _recheck(p, nav, kw, json.loads(json.dumps(dict(rec, sup_R_upper="inf")))) == ""
    assert "malformed" in _recheck(p, nav, kw, dict(rec, sup_R_upper=None))


def test_no_statement_over_an_empty_set():
    """A navigation record with no leaf free of critical points (a budget too small to decide
    any box: every leaf undecided) gives no off-saddle result, not a vacuous "holds" over F3
    minus everything (regression: certify paper-fig3 at 300 NF boxes wrote a record its own
    check refused as malformed)."""
    p, cert = _load("paper-fig3")
    c = p.workspace.certification
    r = prove_navigation(p, kappa=p.workspace.navigation.kappa, delta=c.delta, max_boxes=1,
                         budget_s=60.0)
    tree = NavigationTree.from_dict(r.record["tree"])
    assert r.verdict == "inconclusive"
    assert not np.any((tree.claims == NO_CRITICAL) | (tree.claims == RADIAL))
    assert OS.off_saddle(p, r.record, **_kw(p, cert)) is None


def test_an_unbounded_sound_side_records_no_leaf(one, monkeypatch):
    """sup R <= +inf claims nothing: the prover then keeps no leaf (paper-fig3's deep NF record
    gave 17 MB of leaves for it), the checker accepts the compact record, and a finite sound
    side still needs every leaf (the compact form with a finite sup is malformed)."""
    p, cert, nav, kw, rec, summ, _ = one
    real = OS._Part.record

    def unbounded(self):
        r, lb = real(self)
        return r, np.full_like(lb, np.inf)

    monkeypatch.setattr(OS._Part, "record", unbounded)
    rec_inf, summ_inf, _ = OS.off_saddle(p, nav, budget_s=60.0, max_boxes=2_000, **kw)
    assert summ_inf["sup_R_upper"] == math.inf
    assert set(rec_inf) == {"format", "sup_R_upper", "leaves_recorded"}
    assert _recheck(p, nav, kw, json.loads(json.dumps(rec_inf))) == ""
    assert "malformed" in _recheck(p, nav, kw, dict(rec_inf, sup_R_upper=1.0))
