"""Issue 16: tight sound sides from proved exact forms, structured seeds, statuses, determinism.

Known answers derived independently of the engine: for one robot ``||grad J|| = 2 sqrt(J)`` and
F3 lies in ``J >= delta``, so ``inf ||grad J|| = 2 sqrt(delta)``; for two robots eq 18's ``h`` is
``2 (d - r)^4`` on ``r <= d - delta``, so ``inf h = 2 delta^4``; for ref-three-robots the chain
``0, -5.5, 7 - 0.5/sqrt 2`` gives ``h = 1.5 delta^4 = 0.09375``. The values are re-evaluated
here with mpmath at 50 digits from the SymPy model, not from the engine.
"""

from __future__ import annotations

import json
import math

import mpmath
import numpy as np
import pytest
import sympy as sp

from canav_verify.bounds.bracket import Bracket, certificate_status
from canav_verify.bounds.engine import bound_inf, bound_sup
from canav_verify.bounds.seeds import SeedGeometry, seed_points
from canav_verify.certificates import exact_forms
from canav_verify.certificates.certify import _seeded, certify
from canav_verify.certificates.conditions import lemma1, lemma4
from canav_verify.certificates.exact_forms import with_exact_forms
from canav_verify.certificates.paper_regions import region_of
from canav_verify.certificates.quantities import QuantitySpec
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario
from canav_verify.symbolic.functions import expand_units
from canav_verify.symbolic.spec import exact

ONE_ROBOT = ["ref-one-robot-certified", "paper-fig2", "ref-one-robot-empty",
             "ref-one-robot-certified-moving", "paper-fig2-moving"]


def _specs(name, condition=lemma4):
    """One condition's quantities (with their exact forms) over the paper's regions."""
    ws = load_scenario(name)
    c = ws.certification
    p = prepare(ws)
    delta, eps = exact(c.delta, "delta"), exact(c.epsilon, "epsilon")
    out = {}
    for q in condition.quantities(p, delta=delta, epsilon=eps):
        q = with_exact_forms(p, q, delta=delta, epsilon=eps)
        out[q.name] = QuantitySpec.built(q, region_of(p, q.region, delta=delta, epsilon=eps))
    return p, out, c


def _mp(expr, syms, point):
    """``expr`` at ``point`` with 50-digit mpmath (unit vectors in plain algebra)."""
    f = sp.lambdify(syms, expand_units(expr), modules="mpmath")
    with mpmath.workdps(50):
        return f(*(mpmath.mpf(v) for v in point))


@pytest.mark.parametrize("name", ONE_ROBOT)
def test_one_robot_inf_grad_J_is_2_sqrt_delta(name):
    p, specs, c = _specs(name)
    spec = specs["inf_grad_J"]
    assert isinstance(spec.expr, tuple) and len(spec.expr) == 2  # the proved exact form added
    b = bound_inf(spec.expr, spec.region, max_boxes=200, gap=1e-6, budget_s=600)
    exact_value = 2 * math.sqrt(c.delta)
    assert b.lower <= exact_value  # sound
    assert (exact_value - b.lower) / exact_value <= 1e-3
    # the witness side from the sweet-spot ring seeds, re-evaluated in mpmath at the point
    w = _seeded(b, spec, spec.expr, SeedGeometry.of(p, delta=c.delta, epsilon=c.epsilon))
    assert w.upper >= exact_value and (w.upper - exact_value) / exact_value <= 1e-3
    pt = [w.witness[n] for n in spec.region.names]
    v = _mp(spec.expr[0], spec.region.symbols, pt)
    assert v <= w.upper * (1 + 1e-12) and v >= exact_value * (1 - 1e-12)


def test_one_robot_identity_is_proved_and_refused_for_teams():
    ws = load_scenario("ref-one-robot-certified")
    p, c = prepare(ws), ws.certification
    m = p.model
    form = exact_forms.grad_J_form_one_robot(m, exact(c.delta, "delta"))
    assert form is not None
    # independent: ||grad J||^2 = 4 J at a random point (plain algebra, mpmath)
    rng = np.random.default_rng(3)
    syms = (*m.q, *m.x)
    for _ in range(5):
        pt = rng.uniform(-5, 5, size=4)
        lhs = _mp(m.grad_q_J_norm2_engine, syms, pt)
        assert abs(lhs - 4 * _mp(m.J, syms, pt)) <= 1e-12 * (1 + abs(lhs))
    p2 = prepare(load_scenario("ref-two-robots-one-obstacle"))
    assert exact_forms.grad_J_form_one_robot(p2.model, exact(c.delta, "delta")) is None


def test_two_robots_inf_h_is_2_delta_4_and_the_value_is_exact():
    p, specs, c = _specs("ref-two-robots-one-obstacle", lemma1)
    delta = c.delta
    m = p.model
    (i, j), = m.robot_pairs
    d = float(m.spec.d[(i, j)])
    # independent known answer: h(r) = 2 (d - r)^4 decreases on r <= d - delta (SymPy)
    r = sp.Symbol("r", positive=True)
    d_, delta_ = sp.nsimplify(d), sp.nsimplify(delta)
    hr = 2 * (d_ - r) ** 4
    assert sp.solve(sp.diff(hr, r), r) == [d_]  # the only stationary point is r = d
    assert sp.diff(hr, r).subs(r, d_ - delta_) < 0  # decreasing up to r = d - delta
    assert hr.subs(r, d_ - delta_) == 2 * delta_**4
    geo = SeedGeometry.of(p, delta=delta, epsilon=c.epsilon)
    for name in ("inf_h_printed", "inf_h_active"):
        spec = specs[name]
        assert isinstance(spec.expr, tuple)
        b = bound_inf(spec.expr, spec.region, max_boxes=200, gap=1e-6, budget_s=600)
        target = 2 * delta**4
        assert b.lower <= target and (target - b.lower) / target <= 1e-3
        w = _seeded(b, spec, spec.expr, geo)
        assert (w.upper - target) / target <= 1e-3
        # the model's own h at the witness, 50 digits: a point of the region close to 2 delta^4
        pt = [w.witness[n] for n in spec.region.names]
        v = _mp(spec.expr[0], spec.region.symbols, pt)
        assert target * (1 - 1e-12) <= v <= w.upper * (1 + 1e-12)


def test_three_robot_chain_is_found_and_worth_one_and_a_half_delta_4():
    p, specs, c = _specs("ref-three-robots", lemma1)
    spec = specs["inf_h_active"]
    names = spec.region.names
    # the chain of the issue, in the file frame's axis through the target: 0, -5.5, 7 - 0.5/sqrt2
    s = [0.0, -5.5, 7 - 0.5 / math.sqrt(2)]
    pt = [v for k in range(3) for v in (s[k], 0.0)]
    h = spec.expr[0] if isinstance(spec.expr, tuple) else spec.expr  # the original (gaps)
    assert float(_mp(h, spec.region.symbols, pt)) == pytest.approx(1.5 * c.delta**4, rel=1e-12)
    P = seed_points(SeedGeometry.of(p, delta=c.delta, epsilon=c.epsilon), names)
    assert P.shape[1] == len(names) and np.isfinite(P).all()
    b = bound_inf(spec.expr, spec.region, max_boxes=50, budget_s=600, n_samples=64, n_starts=1)
    w = _seeded(b, spec, spec.expr, SeedGeometry.of(p, delta=c.delta, epsilon=c.epsilon))
    assert w.upper <= 0.0938 and w.lower <= 0.09375


def test_seeds_validate_their_names():
    ws = load_scenario("ref-one-robot-certified")
    p, c = prepare(ws), ws.certification
    g = SeedGeometry.of(p, delta=c.delta, epsilon=c.epsilon)
    from canav_verify.errors import ArgumentError

    with pytest.raises(ArgumentError, match="names"):
        seed_points(g, ["xx", "xy"])
    with pytest.raises(ArgumentError, match="n_directions"):
        seed_points(g, ["q0x", "q0y"], n_directions=0)


def _bracket(status, message):
    return Bracket(kind="inf", region="r", lower=0.0, upper=1.0, witness=None,
                   method="interval-bnb", boxes=1, seconds=0.0, status=status, message=message)


def test_certificate_statuses_say_which_budget_bound():
    assert certificate_status(_bracket("budget", "time budget 3 s")) == "time cap"
    assert certificate_status(_bracket("budget", "box budget 20000")) == "box budget"
    assert certificate_status(_bracket("budget", "open list full (10 boxes)")) == "box budget"
    assert certificate_status(_bracket("converged", "")) == "converged"
    assert certificate_status(_bracket("skipped", "skipped: why")) == "skipped"
    assert certificate_status(Bracket(kind="inf", region="r", lower=math.inf, upper=math.inf,
                                      witness=None, method="m", boxes=1, seconds=0.0,
                                      status="empty-region")) == "empty region"


def _without_timings(d):
    d = json.loads(json.dumps(d))
    for q in d["quantities"].values():
        q["seconds"] = 0.0
    d["provenance"]["timings_s"] = {}
    d["provenance"].pop("created_utc", None)  # the UTC time of the run (metadata)
    nav = d["conditions"].get("navigation") or {}
    for k in [k for k in nav if "seconds" in k]:
        nav[k] = 0.0
    return json.dumps(d, sort_keys=True)


@pytest.mark.slow
def test_two_runs_give_identical_certificates_except_timings():
    ws = load_scenario("ref-one-robot-empty")
    kw = dict(max_boxes=300, navigation_max_boxes=300, budget_s=3000)
    a, b = certify(ws, **kw), certify(ws, **kw)
    assert _without_timings(a.to_dict()) == _without_timings(b.to_dict())
    d = a.to_dict()
    statuses = {q["status"] for q in d["quantities"].values()}
    assert statuses <= {"converged", "box budget", "skipped", "empty region"}  # not the clock
    assert a.warnings == ()
    g = d["quantities"]["inf_grad_J"]
    assert g["source"].startswith("exact form") and g["status"] == "converged"
    assert (1.4142135623730951 - g["lower"]) / 1.4142135623730951 <= 1e-3


def test_a_bracket_is_reproduced_byte_for_byte():
    """Fast representative of the rerun test: a bracket the box budget stops, seeded, twice."""
    p, specs, c = _specs("ref-one-robot-empty")
    spec = specs["sup_J"]
    geo = SeedGeometry.of(p, delta=c.delta, epsilon=c.epsilon)
    texts = []
    for _ in range(2):
        b = bound_sup(spec.expr, spec.region, max_boxes=400, budget_s=3000, gap=1e-9)
        b = _seeded(b, spec, spec.expr, geo)
        d = {**b.to_dict(), "seconds": 0.0, "status": certificate_status(b)}
        texts.append(json.dumps(d) + json.dumps(b.proof.to_dict()))
    assert texts[0] == texts[1] and '"status": "box budget"' in texts[0]


@pytest.mark.parametrize("name", ["ref-one-robot-certified", "ref-one-robot-empty"])
def test_one_robot_without_obstacles_sup_grad_beta_over_beta_is_exact(name):
    p, specs, c = _specs(name)
    spec = specs["sup_grad_beta_over_beta"]
    assert isinstance(spec.expr, tuple)
    top = (float(p.model.spec.R) - float(p.model.spec.robot_radii[0])) ** 2
    exact_value = 2 * math.sqrt(top - c.epsilon) / c.epsilon  # at beta' = epsilon (eq 34)
    b = bound_sup(spec.expr, spec.region, max_boxes=200, gap=1e-6, budget_s=600)
    assert b.upper >= exact_value and (b.upper - exact_value) / exact_value <= 1e-3
    assert b.lower <= exact_value and (exact_value - b.lower) / exact_value <= 1e-3


def test_the_boundary_form_is_refused_with_obstacles():
    p, specs, _ = _specs("paper-fig2")
    assert not isinstance(specs["sup_grad_beta_over_beta"].expr, tuple)


def test_skipped_and_why_not_messages():
    from canav_verify.certificates.certify import _best_of, _skipped, _why_not

    probe = Bracket(kind="inf", region="r", lower=-3.0, upper=1.0, witness={"q0x": 0.0},
                    method="interval-bnb", boxes=1, seconds=0.1, status="budget",
                    message="box budget 1")
    s = _skipped(probe, "skipped: a witness settles it")
    assert (s.status, s.boxes, s.lower, s.upper, s.proof) == ("skipped", 0, -math.inf, 1.0, None)
    assert certificate_status(s) == "skipped" and _why_not(s, 1e-3) == s.message
    assert "relative gap 1.33 > 0.001: the box budget bound first" in _why_not(probe, 1e-3)
    unbounded = Bracket(kind="sup", region="r", lower=math.inf, upper=math.inf, witness=None,
                        method="m", boxes=5, seconds=0.0, status="budget", message="box budget 5")
    assert "unbounded above" in _why_not(unbounded, 1e-3)
    no_sound = Bracket(kind="sup", region="r", lower=2.0, upper=math.inf, witness=None,
                       method="m", boxes=5, seconds=0.0, status="budget", message="box budget 5")
    assert "no finite sound side" in _why_not(no_sound, 1e-3)
    # two runs: the tighter sound side and the better witness side are kept
    a = Bracket(kind="sup", region="r", lower=1.0, upper=3.0, witness={"q0x": 1.0},
                method="interval-bnb", boxes=4, seconds=0.0, status="budget")
    b = Bracket(kind="sup", region="r", lower=0.5, upper=2.0, witness={"q0x": 2.0},
                method="interval-bnb", boxes=6, seconds=0.0, status="budget")
    c = _best_of([a, b], ("original", "centered"))
    assert (c.lower, c.upper, c.witness["q0x"], c.boxes) == (1.0, 2.0, 1.0, 10)
    assert "sound side from centered" in c.message and "(centered;" in c.method


@pytest.mark.parametrize("name, condition", [("ref-one-robot-certified", lemma4),
                                             ("ref-two-robots-one-obstacle", lemma1)])
def test_exact_forms_agree_with_the_original_on_sampled_points_of_the_region(name, condition):
    p, specs, _ = _specs(name, condition)
    rng = np.random.default_rng(7)
    checked = 0
    for spec in specs.values():
        forms = spec.expression(1.0) if spec.uses_floor else spec.expr
        if not isinstance(forms, tuple):
            continue
        reg = spec.region
        P = rng.uniform(reg.lo, reg.hi, size=(4000, reg.dim))
        F = P[reg.feasible(P)]
        assert len(F) > 20
        vals = [sp.lambdify(reg.symbols, expand_units(f), "numpy")(*F.T) for f in forms]
        assert np.allclose(vals[0], vals[1], rtol=1e-9, atol=0.0)
        checked += 1
    assert checked >= 2
