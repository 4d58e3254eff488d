"""Lemma 5's eps_ij (eq 42): bounded from below by inf -Gamma / |Xi|, and the verdict it gives."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from canav_verify.bounds import _compile
from canav_verify.bounds.engine import bound_inf
from canav_verify.bounds.replay import replay
from canav_verify.certificates.conditions import CONDITIONS, CheckContext, lemma5
from canav_verify.certificates.quantities import eps_s_of, lemma5_quantities
from canav_verify.certificates.schema import CertificateModel
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario

ROOT = Path(__file__).parents[1]


@pytest.fixture(scope="module")
def fig2():
    ws = load_scenario("paper-fig2")  # one robot, two obstacles
    return ws, prepare(ws)


def test_one_quantity_per_robot_and_obstacle(fig2):
    ws, p = fig2
    specs = lemma5_quantities(p, delta=ws.certification.delta)
    assert [s.name for s in specs] == ["inf_eps_ij:robot0-obstacle0",
                                       "inf_eps_ij:robot0-obstacle1"]
    assert all(s.kind == "inf" for s in specs)
    # no obstacles: no eps_ij
    ws1 = load_scenario("ref-one-robot-empty")
    assert lemma5_quantities(prepare(ws1), delta=ws1.certification.delta) == []


def test_objective_is_minus_gamma_over_abs_xi_and_below_the_printed_ratio(fig2):
    ws, p = fig2
    m = p.model
    spec = lemma5_quantities(p, delta=ws.certification.delta)[0]
    kappa = sp.Rational(repr(float(ws.navigation.kappa)))
    gamma, xi = m.Gamma(0, 1), m.Xi(0, 1, as_printed=False).xreplace({m.kappa: kappa})
    reg = spec.region
    orig, form = spec.expression()  # one robot: the original and its proved form (issue 16)
    F = _compile.point_function(reg.symbols, [orig, sp.Abs(gamma) / sp.Abs(xi), gamma, form])
    rng = np.random.default_rng(0)
    P = rng.uniform(reg.lo, reg.hi, size=(20000, reg.dim))
    P = P[reg.feasible(P)]
    assert P.shape[0] > 20
    v = F(P)
    ok = np.isfinite(v).all(axis=1)
    assert ok.sum() > 20
    assert np.all(v[ok, 0] <= v[ok, 1] * (1 + 1e-12))  # -Gamma/|Xi| <= |Gamma|/|Xi|
    assert np.all(v[ok, 2] < 0)  # on this scenario Gamma < 0 at every sampled point
    assert np.allclose(v[ok, 3], v[ok, 0], rtol=1e-10)


@pytest.mark.slow  # the replay of an uncoarsened 1e5-leaf tree; the committed check covers it
def test_sound_side_exceeds_epsilon_and_replays(fig2):
    ws, p = fig2
    spec = lemma5_quantities(p, delta=ws.certification.delta)[1]
    b = bound_inf(spec.expression(), spec.region, budget_s=120, max_boxes=200_000, gap=1e-2,
                  split="absolute", seed=0)
    assert ws.certification.epsilon < b.lower <= b.upper
    assert b.lower < eps_s_of(p)[0]  # eps_ij, not eps_s, is what binds eps_1 here
    r = replay(b.proof, spec.expression(), spec.region, b.lower)
    assert r.ok, r.message


def _conditions_items(data):
    """Lemma 5's re-check (the checker's, without replaying fig2's trees)."""
    cm = CertificateModel.model_validate(data)
    prepared = prepare(load_scenario("paper-fig2"))
    recorded = {c.KEY: getattr(cm.conditions, c.KEY) for c in CONDITIONS}
    ctx = CheckContext(prepared, cm.quantities, recorded, cm.proof)
    return {i.name: i.ok for i in lemma5.recheck(ctx, cm.conditions.lemma5)}


def test_committed_fig2_lemma5_holds_and_checker_rederives_it():
    data = json.loads((ROOT / "certificates" / "paper-fig2" / "certificate.json").read_text())
    l5 = data["conditions"]["lemma5"]
    assert l5["verdict"] == "holds" and l5["eps_1_lower"] > l5["epsilon"]
    items = _conditions_items(data)
    assert items["lemma5:verdict"] and items["lemma5:eps_1"]
    bad = copy.deepcopy(data)
    bad["conditions"]["lemma5"]["eps_1_lower"] = 1e9
    assert not _conditions_items(bad)["lemma5:eps_1"]
    low = copy.deepcopy(data)
    q = low["quantities"]["inf_eps_ij:robot0-obstacle1"]
    q["lower"] = 0.5 * l5["epsilon"]  # a weaker eps_ij below epsilon: holds is not derivable
    assert not _conditions_items(low)["lemma5:verdict"]
