"""Each control law's own witness search for the moving-target condition (issue 16)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from types import SimpleNamespace

import mpmath
import numpy as np
import pytest
import sympy as sp

from canav_verify.certificates import conditions as C
from canav_verify.certificates.conditions import moving_target as MT
from canav_verify.certificates.conditions._base import CheckContext, Context
from canav_verify.certificates.conditions.law_witness import law_objectives, search_laws
from canav_verify.certificates.schema import CertificateModel, WitnessModel
from canav_verify.checker.check import _Tools, check_certificate
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario

ROOT = Path(__file__).resolve().parents[1]
MOVING = "ref-one-robot-certified-moving"


@pytest.fixture(scope="module")
def moving():
    p = prepare(load_scenario(MOVING))
    d = json.loads((ROOT / "certificates" / MOVING / "certificate.json").read_text())
    c = p.workspace.certification
    w0 = d["quantities"][MT.RATIO]["witness"]
    start = np.array([*np.ravel(np.asarray(w0["q"]) - p.center), *(np.asarray(w0["x"])
                                                                   - p.center)])
    pts = search_laws(p, delta=c.delta, epsilon=c.epsilon, seed=0, starts=[start])
    return p, d, pts


def _threshold(p, law, w) -> float:
    """``log10`` of the gain above which ``d psi/dt < 0`` at ``w`` under ``u = -mu c grad_q
    psi``, from SymPy's own derivatives of ``psi = ln J - ln(beta')/kappa`` (30 digits): an
    independent derivation of ``log10 R - log10 c``."""
    m, ws = p.model, p.workspace
    k = sp.Rational(repr(ws.navigation.kappa))
    psi = sp.log(m.J) - sp.log(m.beta) / k
    subs = MT._subs(p, w)
    gq = [sp.diff(psi, s).xreplace(subs).evalf(30) for s in m.q]
    gx = [sp.diff(psi, s).xreplace(subs).evalf(30) for s in m.x]
    px = [e.xreplace(subs).evalf(30) for e in MT._phi_x(p)]
    with mpmath.workdps(30):
        J = mpmath.mpf(str(m.J.xreplace(subs).evalf(30)))
        B = mpmath.mpf(str(m.beta.xreplace(subs).evalf(30)))
        kk = mpmath.mpf(str(k.evalf(30)))
        ln_phi = mpmath.log(J) - mpmath.log(J**kk + B) / kk
        ln_c = {"psi": 0, "scheduled": ln_phi,
                "paper": ln_phi + mpmath.log(B) - mpmath.log(J**kk + B)}[law]
        up = sum(mpmath.mpf(str(a)) * mpmath.mpf(str(b)) for a, b in zip(gx, px, strict=True))
        g2 = sum(mpmath.mpf(str(a)) ** 2 for a in gq)
        return float((mpmath.log(up / g2) - ln_c) / mpmath.log(10))


def test_each_law_is_never_below_the_R0_point_and_is_d_psi_dt(moving):
    """Every law's point is certainly in F3 (the checker's arb) and its witness side is at least
    the one at R0's witness; it is the gain threshold of d psi/dt at that point, derived
    independently; on this scenario the search beats R0's point for every law."""
    p, d, pts = moving
    eps = p.workspace.certification.epsilon
    cm = CertificateModel.model_validate(d)
    tools = _Tools(cm, p, 64)
    w0 = cm.quantities[MT.RATIO].witness
    for law in MT.LAWS:
        assert pts[law] is not None
        w, lo = MT.law_point(p, law, w0, pts[law], epsilon=eps)
        assert lo >= MT.law_side(p, law, w0, epsilon=eps)
        assert lo > MT.law_side(p, law, w0, epsilon=eps) + 0.05  # measured: +0.2 .. +92
        assert tools.moving_law_pieces(WitnessModel(q=w.q, x=w.x)) is not None
        assert lo <= _threshold(p, law, w) <= lo + 1e-9 * (1 + abs(lo))


def test_the_search_is_deterministic_and_drops_points_where_R_is_not_positive(moving):
    p, d, pts = moving
    c = p.workspace.certification
    w0 = d["quantities"][MT.RATIO]["witness"]
    start = np.array([*np.ravel(np.asarray(w0["q"]) - p.center), *(np.asarray(w0["x"])
                                                                   - p.center)])
    assert search_laws(p, delta=c.delta, epsilon=c.epsilon, seed=0, starts=[start]) == pts
    V = [np.array([2.0, 2.0]), np.array([-1.0, 1.0]), np.array([1.0, 0.0]), np.ones(2)]
    assert all(np.all(v == -math.inf) for v in law_objectives(V, 3.0).values())  # N < 0, D = 0


def _moving_ctx(p, cm, mt):
    rec = {c.KEY: getattr(cm.conditions, c.KEY) for c in C.CONDITIONS}
    rec["moving_target"] = mt
    return CheckContext(p, cm.quantities, rec, cm.proof, _Tools(cm, p, 64))


def _with_law(mt, law, **update):
    return mt.model_copy(update={"laws": {**mt.laws, law: mt.laws[law].model_copy(
        update=update)}})


def test_the_checker_refuses_a_point_outside_F3_and_a_tampered_value(moving):
    """The laws' witness items: a recorded point re-derives its side in arb; one outside F3
    (the robot on the target, J = 0 < delta) or a side raised by a relative 1e-9 is refused."""
    p, d, pts = moving
    cm = CertificateModel.model_validate(d)
    mt = cm.conditions.moving_target.model_copy(update={"off_saddle": None})
    eps = p.workspace.certification.epsilon
    w, lo = MT.law_point(p, "paper", cm.quantities[MT.RATIO].witness, pts["paper"],
                         epsilon=eps)
    mm = mt.laws["paper"].log10_mu_min.model_copy(update={"lower": lo})
    good = _with_law(mt, "paper", witness=WitnessModel(q=w.q, x=w.x), log10_mu_min=mm)

    def item(model):
        return next(c for c in MT.recheck(_moving_ctx(p, cm, model), model)
                    if c.name == "moving_target:paper:witness")

    assert item(good).ok
    outside = WitnessModel(q=[list(w.x)], x=list(w.x))
    assert not item(_with_law(good, "paper", witness=outside)).ok
    raised = mm.model_copy(update={"lower": lo * (1 + 1e-9)})
    assert not item(_with_law(good, "paper", log10_mu_min=raised)).ok


def test_a_recorded_law_witness_passes_the_whole_check(moving):
    """The committed certificate with each law's point and side from the search put in, and
    sup R's witness side at the psi law's point: every check item passes."""
    p, d, pts = moving
    cm = CertificateModel.model_validate(d)
    eps = p.workspace.certification.epsilon
    mt = d["conditions"]["moving_target"]
    for law in MT.LAWS:
        w, lo = MT.law_point(p, law, cm.quantities[MT.RATIO].witness, pts[law], epsilon=eps)
        mt["laws"][law]["witness"] = {"q": [list(v) for v in w.q], "x": list(w.x)}
        mt["laws"][law]["log10_mu_min"]["lower"] = lo
    mt["sup_R"]["lower"] = MT._R_at(p, SimpleNamespace(**mt["laws"]["psi"]["witness"]),
                                    epsilon=eps)
    cm2 = CertificateModel.model_validate(d)  # the paper law's finding names its new side
    rec = {c.KEY: getattr(cm2.conditions, c.KEY) for c in C.CONDITIONS}
    new = {f.kind: f.model_dump(mode="json") for f in MT.findings(
        Context(p, cm2.quantities, rec), cm2.conditions.moving_target)}
    d["findings"] = [new.get(f["kind"], f) for f in d["findings"]]
    r = check_certificate(d)
    assert r.ok, [(i.name, i.message) for i in r.failures]
    names = {i.name for i in r.items}
    assert {f"moving_target:{n}:witness" for n in MT.LAWS} | {"moving_target:sup_R:witness"} \
        <= names


@pytest.mark.slow
def test_the_team_scheduled_law_fails_at_its_gain():
    """ref-two-robots-one-obstacle (issue 16): R0's witness gives the scheduled law a witness
    side of -4.41; its own search finds a point of F3 (certainly, in arb) where the gain
    threshold of d psi/dt, derived independently, is above the law's gain: fails."""
    p = prepare(load_scenario("ref-two-robots-one-obstacle"))
    c = p.workspace.certification
    pts = search_laws(p, delta=c.delta, epsilon=c.epsilon, seed=0)
    w = SimpleNamespace(**pts["scheduled"])
    lo = MT.law_side(p, "scheduled", w, epsilon=c.epsilon)
    assert lo > MT.gain_of(p.workspace, "scheduled") + 1
    assert lo <= _threshold(p, "scheduled", w) <= lo + 1e-9 * (1 + abs(lo))
