"""Issue 18, item 2: a proved critical point of psi in F3 where the target moves away makes every
gain fail; the checker re-proves it in arb and rejects a tampered one."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from types import SimpleNamespace

import mpmath
import numpy as np
import pytest
import sympy as sp

from canav_verify.certificates.conditions import moving_target as MT
from canav_verify.certificates.conditions._base import CheckContext, Context
from canav_verify.certificates.conditions.moving_witness import prove, saddle_summary
from canav_verify.certificates.schema import CertificateModel
from canav_verify.checker.moving_off_saddle_replay import recheck_off_saddle
from canav_verify.checker.moving_replay import recheck_moving_witness
from canav_verify.navigation.record import CLAIM_NAMES, SADDLES
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario
from canav_verify.workspace import Workspace

ROOT = Path(__file__).resolve().parents[1]
FIG2 = "paper-fig2"


@pytest.fixture(scope="module")
def fig2():
    """paper-fig2 (kappa = 10, below T): its committed certificate's numerical critical points
    of psi (the saddles behind the obstacles) as the navigation record."""
    p = prepare(load_scenario(FIG2))
    cert = json.loads((ROOT / "certificates" / FIG2 / "certificate.json").read_text())
    nav = SimpleNamespace(critical_points=cert["conditions"]["navigation"]["critical_points"],
                          record=cert["proof"].get("navigation"))
    c = p.workspace.certification
    br = {k: (float(v["lower"]), float(v["upper"])) for k, v in cert["quantities"].items()}
    own = prove(p, delta=c.delta, epsilon=c.epsilon, budget_s=0.0, seed=0,
                records={"navigation": nav}, brackets=br)
    cm = CertificateModel.model_validate(cert)
    if MT.SPEED not in cm.quantities:  # a certificate from before the speed-cap bracket
        q = dict(cm.quantities)
        q[MT.SPEED] = q[MT.RATIO]  # any valid bracket: the values play no part here
        cm = cm.model_copy(update={"quantities": q})
    return p, cm, own


def test_a_critical_point_of_psi_in_F3_is_proved(fig2):
    p, _, own = fig2
    w = own.witness
    assert w is not None and own.evidence["moving_away"] >= 1
    assert w["psi_dot_lower"] > 0 and w["N_lower"] > 0


def test_the_witness_at_50_digits(fig2):
    """Independently of the interval code: psi = ln J - ln(beta')/kappa differentiated by SymPy
    at 50 digits at the Krawczyk centre: grad_q psi ~ 0, J >= delta, every beta'_ij >= epsilon,
    and d psi/dt = grad_x psi . Phi x (u = 0) at least the recorded lower bound."""
    p, _, own = fig2
    w = own.witness
    m, ws = p.model, p.workspace
    c = ws.certification
    k = sp.Rational(repr(ws.navigation.kappa))
    psi = sp.log(m.J) - sp.log(m.beta) / k
    y = [float.fromhex(v) for v in w["y"]]
    x = [float.fromhex(v) for v in w["x"]]
    subs = {s: sp.Rational(v) for s, v in zip([*m.q, *m.x], y + x, strict=True)}
    with mpmath.workdps(50):
        g = [abs(sp.diff(psi, s).xreplace(subs).evalf(50)) for s in m.q]
        J = m.J.xreplace(subs).evalf(50)
        betas = [b.xreplace(subs).evalf(50) for b in m.beta_terms.values()]
        off = [sp.Rational(repr(float(v))) for v in p.dynamics_offset]
        Phi = [[sp.Rational(repr(float(v))) for v in row] for row in ws.target.Phi]
        xd = [Phi[r][0] * (subs[m.x[0]] + off[0]) + Phi[r][1] * (subs[m.x[1]] + off[1])
              for r in range(2)]
        dot = sum(sp.diff(psi, m.x[r]).xreplace(subs) * xd[r] for r in range(2)).evalf(50)
    assert max(g) < 1e-6
    assert J >= c.delta and min(betas) >= c.epsilon
    assert dot >= w["psi_dot_lower"] > 0


def test_the_checker_reproves_it_and_rejects_tampering(fig2):
    p, _, own = fig2
    w = own.witness
    assert recheck_moving_witness(w, p) == ""
    shifted = dict(w, q_lo=[float.hex(float.fromhex(v) + 1e-3) for v in w["q_lo"]],
                   q_hi=[float.hex(float.fromhex(v) + 1e-3) for v in w["q_hi"]])
    assert "Krawczyk" in recheck_moving_witness(shifted, p)
    assert "d psi/dt" in recheck_moving_witness(dict(w, psi_dot_lower=2 * w["psi_dot_lower"]),
                                                p)
    far = dict(w, x=[float.hex(float.fromhex(w["x"][0]) + 5.0), w["x"][1]])
    assert "target region" in recheck_moving_witness(far, p)
    assert "malformed" in recheck_moving_witness({"x": w["x"]}, p)


def _tools(p):
    c = p.workspace.certification

    def off(rec, nav, grad_floor):
        return recheck_off_saddle(rec, nav, p, kappa=p.workspace.navigation.kappa,
                                  j_floor=MT.J_floor(p, c.delta), grad_floor=grad_floor,
                                  epsilon=c.epsilon, delta=c.delta)

    return SimpleNamespace(recheck_moving_witness=lambda w: recheck_moving_witness(w, p),
                           recheck_moving_off_saddle=off)


def test_every_law_fails_with_a_finding_and_the_recheck_agrees(fig2):
    p, cm, own = fig2
    rec = {c: getattr(cm.conditions, c) for c in ("lemma4", "navigation")}
    out = MT.derive(Context(p, cm.quantities, rec, own))
    m = out.model
    assert m.verdict == "fails" and m.unmeetable is not None
    for law in MT.LAWS:
        lo, hi = (float(v) for v in (m.laws[law].log10_mu_min.lower,
                                     m.laws[law].log10_mu_min.upper))
        assert lo == hi == math.inf and m.laws[law].verdict == "fails"
    kinds = [f.kind for f in out.findings]
    assert kinds == ["moving-target-unmeetable"]  # no "needs log10 mu >= inf" text
    assert MT.findings(Context(p, cm.quantities, rec), m) == out.findings  # from the model
    ctx = CheckContext(p, cm.quantities, rec, {**cm.proof, **own.records}, _tools(p))
    assert all(c.ok for c in MT.recheck(ctx, m))
    # issue 18 item 2: off NF's saddle boxes a finite gain works for the psi law
    off = m.off_saddle
    n_saddle = sum(cm.conditions.navigation.leaf_counts[CLAIM_NAMES[k]] for k in SADDLES)
    assert off is not None and f"{n_saddle} saddle boxes" in off["region"]
    assert float(off["laws"]["psi"]["log10_mu_min"]["upper"]) < 3.0
    m = m.model_copy(update={"off_saddle": None})  # below: the unmeetable part only
    bad = m.model_copy(update={"unmeetable": dict(m.unmeetable, psi_dot_lower=1.0)})
    assert not all(c.ok for c in MT.recheck(ctx, bad))
    # +inf on the witness side without the proved point is rejected
    bare = m.model_copy(update={"unmeetable": None})
    assert not all(c.ok for c in MT.recheck(ctx, bare))


def test_without_a_proof_the_finding_is_inconclusive_with_the_evidence(fig2):
    p, cm, own = fig2
    rec = {c: getattr(cm.conditions, c) for c in ("lemma4", "navigation")}
    none = SimpleNamespace(witness=None, saddle=own.saddle, evidence=dict(own.evidence,
                                                                          tried=3))
    out = MT.derive(Context(p, cm.quantities, rec, none))
    f = [x for x in out.findings if x.kind == "moving-target-unmeetable-unproved"]
    assert len(f) == 1 and "inconclusive" in f[0].text and "none was proved" in f[0].text
    assert out.model.laws["psi"].verdict == "inconclusive"


def test_saddle_boxes_of_the_navigation_record(fig2):
    """paper-fig2's NF record closes boxes with the saddle claim in its forms (natural, per term,
    centred): the summary counts them all, and their bounding box holds the saddles behind the
    obstacles."""
    p, cm, own = fig2
    s = own.saddle
    counts = cm.conditions.navigation.leaf_counts
    assert s["boxes"] == sum(counts[CLAIM_NAMES[k]] for k in SADDLES) > 0
    assert 0 < s["fraction"] < 0.05 and s["volume"] > 0  # a small part of the root box
    bb = s["bounding_box"]
    for c in cm.conditions.navigation.critical_points:
        qx, qy = c["q"][0]
        assert bb["lo"][0][0] <= qx <= bb["hi"][0][0] and bb["lo"][0][1] <= qy <= bb["hi"][0][1]
    assert sum(g["boxes"] for g in s["groups"]) == s["boxes"]
    assert s["undecided_boxes"] == 0  # NF holds on paper-fig2
    assert sum(g["volume"] for g in s["groups"]) == pytest.approx(s["volume"])
    assert saddle_summary(p, None) is None
    rec = {c: getattr(cm.conditions, c) for c in ("lemma4", "navigation")}
    m = MT.derive(Context(p, cm.quantities, rec, own)).model
    assert "not a convergence theorem" in m.nf_saddle["statement"]


def test_an_inconclusive_navigation_record_is_said_so():
    """paper-fig5's committed NF record is inconclusive (undecided boxes; paper-fig3's holds since
    round 8): the statement must not say that the critical points were excluded."""
    p = prepare(load_scenario("paper-fig5"))
    cert = json.loads((ROOT / "certificates" / "paper-fig5" / "certificate.json").read_text())
    assert cert["conditions"]["navigation"]["verdict"] == "inconclusive"
    s = saddle_summary(p, cert["proof"]["navigation"])
    assert s["undecided_boxes"] == cert["conditions"]["navigation"]["leaf_counts"]["undecided"]
    text = MT._nf_saddle(SimpleNamespace(saddle=s))["statement"]
    assert "not complete" in text and "excluded" not in text


def test_static_target_finding():
    p = prepare(load_scenario("ref-one-robot-certified"))
    out = MT.derive(Context(p, {}, {}))
    assert [f.kind for f in out.findings] == ["static-target"]
    assert out.findings[0].text.startswith("static target: Lemma 6 holds trivially")


def test_static_target_has_no_witness_to_prove():
    p = prepare(load_scenario("ref-one-robot-certified"))
    own = prove(p, delta=0.5, epsilon=2.0, budget_s=0.0, seed=0, records=None)
    assert own.witness is None and own.saddle is None


def test_reversed_motion_gives_a_different_or_no_witness(fig2):
    """With Phi reversed the proved point's (grad_x J)^T Phi x changes sign, so it is no longer
    a witness; any witness found then has its own positive bound."""
    p, cm, own = fig2
    d = p.workspace.to_dict()
    d["target"]["Phi"] = (-np.asarray(d["target"]["Phi"])).tolist()
    p2 = prepare(Workspace.from_dict(d))
    nav = SimpleNamespace(critical_points=cm.conditions.navigation.critical_points, record=None)
    c = p2.workspace.certification
    own2 = prove(p2, delta=c.delta, epsilon=c.epsilon, budget_s=0.0, seed=0,
                 records={"navigation": nav})
    if own2.witness is not None:
        assert own2.witness["y"] != own.witness["y"] and own2.witness["psi_dot_lower"] > 0
    assert recheck_moving_witness(copy.deepcopy(own.witness), p2) != ""
