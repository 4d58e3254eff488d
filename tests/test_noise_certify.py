"""certify and check of the communication-noise receiver (eq 51): the goal set as a condition."""

from __future__ import annotations

import json
import math
from fractions import Fraction

import numpy as np
import pytest

from canav_verify.certificates.certify import certify
from canav_verify.certificates.conditions import PAPER_ROUTE, noise_goal
from canav_verify.certificates.verdicts import FAILS, HOLDS, INCONCLUSIVE, NOT_APPLICABLE, combine
from canav_verify.checker.check import check_certificate
from canav_verify.navigation import compose
from canav_verify.navigation.evaluators import ClaimEvaluators, as_arrays, quad_upper
from canav_verify.navigation.nf_region import navigation_region
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario
from canav_verify.workspace import Workspace


def _small(*, obstacle: bool = True, **certification) -> Workspace:
    """paper-fig4's channel, one robot, one attenuating obstacle (or none), a static target."""
    d = load_scenario("paper-fig4").model_dump(mode="python")
    d["robots"] = d["robots"][:1]
    d["obstacles"] = d["obstacles"][1:2] if obstacle else []  # building-south, 0.7 dB/m
    d["target"]["Phi"] = [[0.0, 0.0], [0.0, 0.0]]
    d["target"]["region"] = {"center": [70.0, 50.0], "radius": 0.5}
    d["certification"].update({"budget_s": 5.0, "navigation_max_boxes": 300, **certification})
    return Workspace.from_dict(d)


@pytest.mark.parametrize("ell, delta", [(0.0, 1.0), (1e-300, 1.0), (0.1, 0.2), (3.7, 1e-17),
                                        (-5.0, 0.5), (-math.inf, 2.0), (1.0, 2.0**-60)])
def test_the_goal_level_is_a_double_at_most_inf_J_plus_delta(ell, delta):
    g = noise_goal.level_of(ell, delta)
    floor = max(ell, 0.0) if math.isfinite(ell) else 0.0
    assert Fraction(g) <= Fraction(floor) + Fraction(delta)  # inside the tracking set
    assert g >= delta * (1 - 2**-52) and g >= floor  # and no looser than one ulp


def test_not_applicable_sinks_a_conjunction_but_not_a_refutation():
    assert combine([HOLDS, NOT_APPLICABLE, INCONCLUSIVE]) == NOT_APPLICABLE
    assert combine([NOT_APPLICABLE, FAILS]) == FAILS
    assert combine([HOLDS, HOLDS]) == HOLDS


def test_the_packet_dropping_goal_level_is_delta_and_has_no_override():
    p = prepare(load_scenario("paper-fig2"))
    assert noise_goal.goal_level(p, {}) == p.workspace.certification.delta
    assert all(noise_goal.override(k, p) is None for k in PAPER_ROUTE)
    assert noise_goal.quantities(p, delta=1, epsilon=1) == []


def test_eq51_lemmas_do_not_apply_where_J_is_not_C1():
    p = prepare(_small())
    for key in ("lemma1", "lemma4", "lemma5", "lemma6"):
        verdict, reason = noise_goal.override(key, p)
        assert verdict == NOT_APPLICABLE and reason.startswith("not applicable to eq 51")
    assert noise_goal.override("validity", p) is None
    assert noise_goal.override("navigation", p) is None


def _certify_and_check(ws, **budgets):
    cert = certify(ws, **budgets)
    d = json.loads(cert.to_json())
    c = d["conditions"]
    g = c["noise_goal"]
    lo = float(d["quantities"]["inf_J"]["lower"])
    assert d["quantities"]["inf_J"]["region"] == "F'"
    assert g["goal_level"] == noise_goal.level_of(lo, ws.certification.delta)
    assert c["navigation"]["delta"] == g["goal_level"]  # NF's region is J >= goal level
    assert {c[k]["verdict"] for k in ("lemma1", "lemma4", "lemma5", "lemma6")} == {
        NOT_APPLICABLE}  # the near-field kink is in the workspace
    assert d["route"] != "paper"  # a route with a lemma that does not apply never holds
    assert "objective-not-C1" in {f["kind"] for f in d["findings"]}
    rep = check_certificate(d)
    assert rep.ok, [(i.name, i.message) for i in rep.items if not i.ok]
    # a changed goal level, or a lemma claimed to apply, is caught
    bad = json.loads(cert.to_json())
    bad["conditions"]["noise_goal"]["goal_level"] = g["goal_level"] * 2
    assert not check_certificate(bad).ok
    bad = json.loads(cert.to_json())
    bad["conditions"]["lemma5"]["verdict"] = INCONCLUSIVE
    names = {i.name for i in check_certificate(bad).items if not i.ok}
    assert "lemma5:applicability" in names
    return d


def test_certify_and_check_a_small_noise_world():
    """One robot, no obstacle: NF certifies eq 51's receiver (the route is navigation)."""
    d = _certify_and_check(_small(obstacle=False, budget_s=1.0), max_boxes=20)
    assert d["verdict"] == HOLDS and d["route"] == "navigation"


@pytest.mark.slow
def test_certify_and_check_a_small_noise_world_with_a_shadow():
    """One attenuating obstacle (tangent rays in F'): certified or not, the check passes."""
    d = _certify_and_check(_small(), max_boxes=300)
    assert d["conditions"]["noise_goal"]["shadow_rays"] == [0]


def _curvature_upper(ev, lo, hi, kappa=10.0, n_eta=16, seed=0):
    """Sound upper ends of eta^T (kappa J^2 hess psi) eta on one box, for random eta."""
    V = ev.pieces(lo[None, :], hi[None, :])
    sel, inv = ev.selectors(np.zeros(1, dtype=np.int64))
    C = compose.curvature(ev.layout, V, kappa, sel, inv)
    CLO, CHI = as_arrays([C[k] for k in ev.upper])
    rng = np.random.default_rng(seed)
    E = rng.normal(size=(n_eta, ev.psi.dim))
    E /= np.linalg.norm(E, axis=1, keepdims=True)
    return np.array([quad_upper(CLO, CHI, e[None, :], ev.upper)[0] for e in E])


def _box(prepared, q_file, half):
    q = prepared.to_centred(np.asarray(q_file, dtype=float))
    x = prepared.to_centred(np.array([70.0, 50.0]))
    c = np.array([q[0], q[1], x[0], x[1]])
    h = np.array([half, half, 1e-3, 1e-3])
    return c - h, c + h


def _kink_check(p, kinks):
    ev = ClaimEvaluators(navigation_region(p, delta=1.0))
    for q_file in kinks:
        up = _curvature_upper(ev, *_box(p, q_file, 1e-3))
        assert np.all(up == np.inf), up
    off = _curvature_upper(ev, *_box(p, [62.0, 50.0], 1e-3))
    assert np.all(np.isfinite(off))


def test_no_saddle_claim_on_a_box_straddling_the_near_field_kink():
    """eq 51's J is not C^1 on the circle ||q - q_b|| = d_0 = 1 (a convex kink): the saddle
    claim's enclosure there is unbounded above (a box straddling it is never closed as a
    saddle), while it is finite on a box off it."""
    _kink_check(prepare(_small(obstacle=False)), [np.array([51.0, 50.0])])


@pytest.mark.slow
def test_no_saddle_claim_on_a_box_straddling_a_tangent_ray():
    """The same on the tangent ray from the base station to building-south (the chord grows
    like the square root of the depth into the shadow) and on the near-field circle."""
    b, c, r = np.array([50.0, 50.0]), np.array([44.0, 28.0]), 5.0
    w = c - b
    a = math.atan2(w[1], w[0]) + math.asin(r / math.hypot(*w))
    _kink_check(prepare(_small()), [b + 35.0 * np.array([math.cos(a), math.sin(a)]),
                                    b + np.array([1.0, 0.0])])


@pytest.mark.slow
def test_certify_and_check_paper_fig4_end_to_end():
    cert = certify(load_scenario("paper-fig4"), max_boxes=300, navigation_max_boxes=500)
    d = json.loads(cert.to_json())
    assert d["conditions"]["noise_goal"]["verdict"] in (HOLDS, INCONCLUSIVE)
    assert d["conditions"]["lemma1"]["verdict"] == NOT_APPLICABLE
    rep = check_certificate(d)
    assert rep.ok, [(i.name, i.message) for i in rep.items if not i.ok]
