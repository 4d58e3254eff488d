"""The moving-target condition (issue 18): its decomposition, its gains and its re-check."""

from __future__ import annotations

import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import sympy as sp

from canav_verify.certificates import conditions as C
from canav_verify.certificates.conditions import moving_target as MT
from canav_verify.certificates.conditions._base import CheckContext, Context
from canav_verify.certificates.schema import CertificateModel
from canav_verify.checker.check import _Tools
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario

ROOT = Path(__file__).resolve().parents[1]
MOVING = "ref-one-robot-certified-moving"


@pytest.fixture(scope="module")
def moving():
    ws = load_scenario(MOVING)
    p = prepare(ws)
    cert = json.loads((ROOT / "certificates" / MOVING / "certificate.json").read_text())
    return p, CertificateModel.model_validate(cert)


UNITS = [{"UnitX": lambda a, b: a / np.hypot(a, b), "UnitY": lambda a, b: b / np.hypot(a, b)},
         "numpy"]


def _f3_samples(p, n, seed):
    """Points of F3 (J >= delta, every beta'_ij >= epsilon), x in the target disc (model frame)."""
    m, ws = p.model, p.workspace
    c = ws.certification
    syms = m.symbols
    J = sp.lambdify(syms, m.J, "numpy")
    betas = [sp.lambdify(syms, b, "numpy") for b in m.beta_terms.values()]
    rng = np.random.default_rng(seed)
    R = float(m.spec.R)
    reg = ws.target.region
    cx, cy = np.asarray(reg.center) - p.center
    pts = []
    while len(pts) < n:
        q = rng.uniform(-R, R, size=(4096, m.dim))
        a = rng.uniform(0, 2 * np.pi, 4096)
        r = reg.radius * np.sqrt(rng.uniform(0, 1, 4096))
        x = np.stack([cx + r * np.cos(a), cy + r * np.sin(a)], axis=1)
        z = np.hstack([q, x])
        ok = J(*z.T) >= c.delta
        for b in betas:
            ok &= b(*z.T) >= c.epsilon
        pts += list(z[ok])
    return np.array(pts[:n])


def _psi_dot(p, mu):
    """``d psi/dt`` under ``u = -mu grad_q psi`` with ``x_dot = Phi x`` (numpy, from SymPy)."""
    m, ws = p.model, p.workspace
    k = sp.Rational(repr(ws.navigation.kappa))
    psi = sp.log(m.J) - sp.log(m.beta) / k
    gq = [sp.diff(psi, s) for s in m.q]
    gx = [sp.diff(psi, s) for s in m.x]
    off = p.dynamics_offset
    Phi = np.array(ws.target.Phi, dtype=float)
    fq = sp.lambdify(m.symbols, gq, "numpy")
    fx = sp.lambdify(m.symbols, gx, "numpy")

    def f(z):
        g = np.array(fq(*z.T))
        h = np.array(fx(*z.T))
        xdot = Phi @ (z[:, -2:] + off).T
        return -mu * np.sum(g * g, axis=0) + np.sum(h * xdot, axis=0)
    return f


def test_decomposition_holds_pointwise(moving):
    """``R <= max(0, R0) / (1 - t/kappa)^2`` with t the eq 32 ratio at the point, on F3."""
    p, _ = moving
    m = p.model
    eps = p.workspace.certification.epsilon
    k = p.workspace.navigation.kappa
    R = sp.lambdify(m.symbols, MT.ratio_expression(p, epsilon=eps), UNITS)
    R0 = sp.lambdify(m.symbols, m.J * MT._numerator(p) / m.grad_q_J_norm2_engine, UNITS)
    t = sp.lambdify(m.symbols, m.J * m.grad_beta_norm_over_beta
                    / sp.sqrt(m.grad_q_J_norm2_engine), UNITS)
    z = _f3_samples(p, 2000, seed=1)
    tv = t(*z.T)
    assert np.all(tv < k)
    bound = np.maximum(R0(*z.T), 0) / (1 - tv / k) ** 2
    assert np.all(R(*z.T) <= bound * (1 + 1e-9) + 1e-12)


def test_psi_decreases_on_F3_at_the_certified_gain(moving):
    """At mu just above the sound side of the psi law, d psi/dt < 0 at every sampled F3 point;
    at the witness, a gain below the witness side makes psi increase."""
    p, cm = moving
    psi = cm.conditions.moving_target.laws["psi"]
    lo, hi = (float(v) for v in (psi.log10_mu_min.lower, psi.log10_mu_min.upper))
    assert -math.inf < lo <= hi < math.inf
    z = _f3_samples(p, 3000, seed=2)
    assert np.all(_psi_dot(p, 10.0**hi * (1 + 1e-9))(z) < 0)
    w = psi.witness or cm.quantities[MT.RATIO].witness  # issue 16: the law's own point
    zw = np.array([[*np.ravel(np.asarray(w.q) - p.center), *(np.asarray(w.x) - p.center)]])
    assert _psi_dot(p, 10.0**lo * 0.99)(zw)[0] > 0


def test_the_paper_law_needs_an_astronomical_gain(moving):
    _, cm = moving
    laws = cm.conditions.moving_target.laws
    assert float(laws["paper"].log10_mu_min.lower) > MT.UNREALISTIC_LOG10_MU
    assert float(laws["psi"].log10_mu_min.upper) < 3
    assert any(f.kind == "gain-unrealistic" for f in cm.findings)
    assert cm.route == "navigation" and cm.certified


def _ctx(p, cm, mt):
    rec = {c.KEY: getattr(cm.conditions, c.KEY) for c in C.CONDITIONS}
    rec["moving_target"] = mt
    return CheckContext(p, cm.quantities, rec, cm.proof, _Tools(cm, p, 64))


def test_recheck_accepts_and_rejects_a_lowered_gain(moving):
    p, cm = moving
    # the condition on all of F3 (the off-saddle entry needs the checker's tools: its own test)
    mt = cm.conditions.moving_target.model_copy(update={"off_saddle": None})
    assert all(c.ok for c in MT.recheck(_ctx(p, cm, mt), mt))
    psi = mt.laws["psi"]
    lo, hi = float(psi.log10_mu_min.lower), float(psi.log10_mu_min.upper)
    lowered = psi.log10_mu_min.model_copy(update={"upper": (lo + hi) / 2})  # still >= lower
    bad = mt.model_copy(update={"laws": {**mt.laws, "psi": psi.model_copy(
        update={"log10_mu_min": lowered})}})
    assert not all(c.ok for c in MT.recheck(_ctx(p, cm, bad), bad))


def test_static_target_holds_trivially():
    p = prepare(load_scenario("ref-one-robot-certified"))
    assert MT.quantities(p, delta=0.5, epsilon=2.0) == []
    out = MT.derive(Context(p, {}, {}))
    assert out.model.static and out.model.verdict == "holds" and "static" in out.model.note


@pytest.mark.parametrize(("paper", "nav", "mt", "want"), [
    ("holds", "fails", "fails", ("holds", "paper")),
    ("fails", "holds", "holds", ("holds", "navigation")),
    ("fails", "holds", "inconclusive", ("inconclusive", "none")),
    ("fails", "fails", "holds", ("fails", "none")),
    ("inconclusive", "fails", "fails", ("inconclusive", "none")),
])
def test_overall_verdict_takes_either_route(paper, nav, mt, want):
    v = SimpleNamespace
    conds = {k: v(verdict=paper) for k in C.PAPER_ROUTE}
    conds["lemma1"] = v(verdict=paper)
    conds["navigation"], conds["moving_target"] = v(verdict=nav), v(verdict=mt)
    assert C.overall(conds) == want


def test_a_team_has_no_positive_floor_of_phi_on_F3():
    """F_d (eq 22) also asks every pair apart, so a team's F3 holds points with J < delta: the
    scheduled and paper laws then have no finite sound side, the psi law still has one."""
    team = prepare(load_scenario("ref-two-robots-one-obstacle"))
    assert MT.J_floor(team, 1.0) == 0.0
    assert MT.J_floor(prepare(load_scenario("ref-one-robot-empty")), 0.5) == 0.5
    kw = {"delta": 0.0, "epsilon": 1.0, "sup_J": 100.0, "sup_beta": 1e6}
    for law in ("scheduled", "paper"):
        assert MT._log10_mu_min(team, law, (0.1, 1.0), None, **kw)[1] == math.inf
    assert MT._log10_mu_min(team, "psi", (0.1, 1.0), None, **kw)[1] < 0.01


def _with_sim(ws, **sim):
    from canav_verify.workspace import Workspace

    d = ws.to_dict()
    d["simulation"] = {**d["simulation"], **sim}
    return Workspace.from_dict(d)


@pytest.mark.parametrize(("v_max", "want"), [(0.01, "fails"), (0.08, "inconclusive"),
                                             (1.0, "holds")])
def test_speed_cap_needs_v_max_above_sup_V(moving, v_max, want):
    p, _ = moving
    V = (0.0498, 0.1213)  # one robot: sup V is about the target's top speed 0.01 * 5 m/s
    cap = MT.speed_cap(_with_sim(p.workspace, v_max=v_max), V)
    assert cap["applies"] and cap["verdict"] == want
    assert MT.law_and_cap("holds", cap) == want
    assert MT.law_and_cap("fails", cap) == "fails"
    free = MT.speed_cap(p.workspace, V)
    assert not free["applies"] and MT.law_and_cap("inconclusive", free) == "inconclusive"
    # the paper's law is never capped by the simulator
    paper = MT.speed_cap(_with_sim(p.workspace, v_max=v_max, law="paper"), V)
    assert not paper["applies"]


def test_V_at_a_point_matches_the_closed_form(moving):
    """One robot, no obstacle: V = (grad_x J)^T Phi x / ||grad_q J - (J/kappa) grad beta'/beta'||
    with grad_q J = -grad_x J = 2 (n - r_s) (q - x) / n and grad beta' = -2 q (by hand)."""
    p, _ = moving
    ws = p.workspace
    kappa, rs = ws.navigation.kappa, ws.sensing.r_s
    Rb = float(p.effective.radius) - ws.robots[0].radius
    q, x = np.array([-6.0, 3.0]), np.array([4.5, 0.25])
    n = np.linalg.norm(q - x)
    J = (n - rs) ** 2
    beta = Rb**2 - q @ q
    gq = 2 * (n - rs) * (q - x) / n
    D = gq - J / kappa * (-2 * q) / beta
    want = (-gq) @ (np.asarray(ws.target.Phi) @ x) / np.linalg.norm(D)
    w = SimpleNamespace(q=[q.tolist()], x=x.tolist())
    got = MT._V_at(p, w, epsilon=ws.certification.epsilon)
    assert got == pytest.approx(want, rel=1e-12)
    assert abs(want) <= np.linalg.norm(np.asarray(ws.target.Phi) @ x) / (1 - 1e-9) * np.linalg.norm(
        gq) / np.linalg.norm(D)


@pytest.mark.slow
def test_a_cap_below_the_target_speed_fails_and_is_rechecked():
    """ref-one-robot-certified-moving with v_max = 0.01 m/s, below the target's 0.04-0.05 m/s:
    the capped psi law cannot keep up where the cap binds; certified, then checked."""
    from canav_verify.certificates.certify import certify
    from canav_verify.checker import check_certificate

    ws = _with_sim(load_scenario(MOVING), v_max=0.01)
    cert = certify(ws, max_boxes=50_000, navigation_max_boxes=50_000)
    d = cert.model.model_dump(mode="json")
    mt = d["conditions"]["moving_target"]
    assert mt["speed_cap"]["applies"] and mt["speed_cap"]["verdict"] == "fails"
    assert mt["laws"]["psi"]["verdict"] == "holds" and mt["verdict"] == "fails"
    assert float(mt["speed_cap"]["sup_V"]["lower"]) > 0.04
    assert check_certificate(d).ok
