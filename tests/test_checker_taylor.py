"""The checker's own Taylor and monotonicity tests (checker.taylor) and their replay."""

from __future__ import annotations

import json
import math

import mpmath
import numpy as np
import pytest
import sympy as sp

from canav_verify.bounds.coarsen import coarsen
from canav_verify.bounds.engine import bound_sup
from canav_verify.bounds.options import SearchOptions
from canav_verify.bounds.region import Region
from canav_verify.bounds.taylor import SecondOrder, log_parts
from canav_verify.certificates import certify as certify_module
from canav_verify.certificates.quantities import paper_quantities
from canav_verify.checker import fpu_mode
from canav_verify.checker.leaf_replay import replay_tree
from canav_verify.checker.taylor import TaylorTest, log_form
from canav_verify.checker.tree_reader import read_tree
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario
from canav_verify.symbolic.spec import exact
from tests.test_bounds_taylor import a, b, small_world

pytestmark = pytest.mark.skipif(not fpu_mode.available(),
                                reason=f"fast arithmetic off: {fpu_mode.reason()}")
x = sp.Symbol("x")


def test_log_form_checks_each_clamp_against_the_region():
    f, region = small_world(1)
    assert log_form(f, region.constraint) is not None
    assert log_form(f, region.constraint.args[0]) is None  # a clamp the region does not imply
    assert log_form(sp.Abs(a) * sp.Max(1, a), a >= 1) is None
    assert log_form(a * sp.Max(1, a), a >= 1) is None  # a factor of no sign by its form


def test_known_answers_of_the_two_tests():
    region = Region((x,), ([0.0], [4.0]), sp.And(x >= 1, x <= 3))
    f = sp.Max(1, x)  # max 3 at x = 3
    lo, hi = np.array([[1.5], [2.5], [2.5]]), np.array([[2.0], [3.0], [3.0]])
    # [1.5, 2] holds no maximiser: proved whatever the claim (the monotonicity test)
    assert TaylorTest(f, [x], region, 0.5).proves(lo[:1], hi[:1])[0]
    # [2.5, 3] holds it: a claim below 3 is refused, 3.02 is proved by the Taylor bound
    assert not TaylorTest(f, [x], region, 3 * (1 - 1e-9)).proves(lo[1:2], hi[1:2])[0]
    assert TaylorTest(f, [x], region, 3.02).proves(lo[2:], hi[2:])[0]
    # the same answers in arb balls (the replay's arb stage)
    assert TaylorTest(f, [x], region, 0.5).proves_arb(lo[0], hi[0])
    assert not TaylorTest(f, [x], region, 3 * (1 - 1e-9)).proves_arb(lo[1], hi[1])
    assert TaylorTest(f, [x], region, 3.02).proves_arb(lo[2], hi[2])


def _rises_along_a_coordinate(f, region, p, eta) -> bool:
    """Some ``p + t s e_k`` (t a fraction of the widening) is feasible with a larger ``f``."""
    F = sp.lambdify((a, b), f, "mpmath")
    with mpmath.workdps(50):
        v = F(*[mpmath.mpf(float(t)) for t in p])
        for k in range(2):
            for s in (1.0, -1.0):
                q = p.copy()
                q[k] += s * eta[k] / 4
                if region.feasible(q[None])[0] and F(*[mpmath.mpf(float(t)) for t in q]) > v:
                    return True
    return False


@pytest.mark.parametrize("seed", range(2))
def test_a_claim_below_a_value_is_refused_unless_the_box_holds_no_maximiser(seed):
    f, region = small_world(seed)
    F = sp.lambdify((a, b), f, "mpmath")
    rng = np.random.default_rng(10 + seed)
    c = rng.uniform(region.lo, region.hi, (60, 2))
    w = rng.choice([0.01, 0.2, 1.0], size=(60, 1))
    lo, hi = c - w / 2, c + w / 2
    engine = SecondOrder(log_parts(f, region.constraint), region.symbols, region.lo, region.hi)
    up = engine.evaluate(lo, hi)[0]
    n_refused = n_agree = 0
    for i in range(60):
        pts = rng.uniform(lo[i], hi[i], (30, 2))
        pts = pts[region.feasible(pts)]
        if not len(pts):
            continue
        with mpmath.workdps(50):
            vals = [F(*[mpmath.mpf(float(t)) for t in p]) for p in pts]
        j = int(np.argmax([float(v) for v in vals]))
        claim = float(vals[j]) * (1 - 1e-9)
        T = TaylorTest(f, [a, b], region, claim)
        if T.proves(lo[[i]], hi[[i]])[0] or T.proves_arb(lo[i], hi[i]):
            # only the monotonicity test may prove it: f rises from the point within the region
            assert _rises_along_a_coordinate(f, region, pts[j], (hi[i] - lo[i]) / 256)
        else:
            n_refused += 1
        if math.isfinite(up[i]):  # the engine's Taylor bound re-proves, 1e-3 above in log
            # (the two Hessian enclosures come from different generated code: on 1 m boxes the
            # checker's was measured up to 3e-4 wider)
            claim = math.exp(up[i] + 1e-3)
            T = TaylorTest(f, [a, b], region, claim)
            assert T.proves(lo[[i]], hi[[i]])[0] and T.proves_arb(lo[i], hi[i])
            n_agree += 1
    assert n_refused >= 5 and n_agree >= 5  # both cases occur


def _tree(f, region, **kw):
    bnd = certify_module._widen_sound_side(bound_sup(f, region, options=SearchOptions(
        max_boxes=3000, gap=1e-6, split="absolute", contract=True, **kw)))
    return bnd, read_tree(json.loads(json.dumps(coarsen(bnd.proof, region, f,
                                                        bnd.sound).to_dict())))


def test_a_small_taylor_tree_replays_and_tampered_claims_are_refused():
    f, region = small_world(2)
    plain, _ = _tree(f, region)
    bnd, tree = _tree(f, region, taylor=True)
    assert bnd.upper <= plain.upper
    for arith in ("auto", "arb"):  # the fast path, and arb alone (proves_arb)
        res = replay_tree(tree, [f], region, bnd.upper, arith=arith)
        assert res.ok, res.message
        # a claim below the witness's value cannot be proved by any sound test
        worse = replay_tree(tree, [f], region, bnd.lower * (1 - 1e-7), arith=arith)
        assert not worse.ok and "does not re-prove" in worse.message
    # the same tree over a region without the obstacle conjunct: the clamp is no longer
    # implied, so neither test applies, and the bigger region's sup may be higher
    wider = Region(region.symbols, (region.lo, region.hi), region.constraint.args[0])
    assert not replay_tree(tree, [f], wider, bnd.upper).ok


@pytest.mark.slow
def test_paper_fig3_sup_beta_grad_x_J_norm_x_converges_and_replays():
    ws = load_scenario("paper-fig3")
    c = ws.certification
    p = prepare(ws)
    (spec,) = [s for s in paper_quantities(p, delta=exact(c.delta, "delta"),
                                           epsilon=exact(c.epsilon, "epsilon"))
               if s.name == "sup_beta_grad_x_J_norm_x"]
    opts = SearchOptions(budget_s=3000, max_boxes=200_000, gap=1e-3, seed=c.seed,
                         split="absolute", centered=True, contract=True, taylor=True)
    bnd = certify_module._widen_sound_side(bound_sup(spec.expr, spec.region, options=opts))
    assert bnd.status == "converged"
    tree = read_tree(json.loads(json.dumps(coarsen(bnd.proof, spec.region, spec.expr,
                                                   bnd.sound).to_dict())))
    res = replay_tree(tree, [spec.expr], spec.region, bnd.upper)
    assert res.ok, res.message
    worse = replay_tree(tree, [spec.expr], spec.region, bnd.lower * (1 - 1e-6))
    assert not worse.ok
