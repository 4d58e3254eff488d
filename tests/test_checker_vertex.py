"""The checker's own vertex test (checker.vertex) and its replay of a vertex-bounded tree."""

from __future__ import annotations

import json

import mpmath
import numpy as np
import pytest
import sympy as sp

from canav_verify.bounds.coarsen import coarsen
from canav_verify.bounds.engine import bound_inf, bound_sup
from canav_verify.bounds.options import SearchOptions
from canav_verify.bounds.region import Region
from canav_verify.bounds.vertex import vertex_evaluator, vertex_parts
from canav_verify.certificates import certify as certify_module
from canav_verify.certificates.quantities import paper_quantities
from canav_verify.checker import fpu_mode
from canav_verify.checker.leaf_replay import replay_tree
from canav_verify.checker.tree_reader import read_tree
from canav_verify.checker.vertex import VertexTest, split_norm
from canav_verify.errors import ArgumentError
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario
from canav_verify.symbolic.spec import exact
from tests.test_bounds_vertex import Q, _eq34_form

pytestmark = pytest.mark.skipif(not fpu_mode.available(),
                                reason=f"fast arithmetic off: {fpu_mode.reason()}")
x, y = sp.symbols("x y")


def test_known_answer_and_a_claim_below_it():
    f = sp.sqrt((x - y)**2 + (x + y)**2)  # max 2 on [0, 1]^2, at (1, 1)
    lo, hi = np.array([[0.0, 0.0]]), np.array([[1.0, 1.0]])
    assert VertexTest(f, [x, y], 2.0 + 1e-12).proves(lo, hi)[0]
    assert not VertexTest(f, [x, y], 2.0 - 1e-12).proves(lo, hi)[0]


@pytest.mark.parametrize("form", [x + y, sp.sqrt(x**2 + y), sp.sqrt((x * y)**2)])
def test_other_shapes_prove_nothing(form):
    assert split_norm(form, [x, y]) is None
    assert not VertexTest(form, [x, y], 1e300).proves(np.zeros((1, 2)), np.ones((1, 2)))[0]


def test_never_proves_a_claim_below_a_value_and_agrees_with_the_engine():
    f = _eq34_form()
    exact_f = sp.lambdify(Q, f, "mpmath")
    engine = vertex_evaluator(Q, vertex_parts(f, Q))
    rng = np.random.default_rng(3)
    a = rng.uniform(0, 2 * np.pi, (20, 1))
    centres = np.vstack([np.hstack([40.9 * np.c_[np.cos(a), np.sin(a)],
                                    40.9 * np.c_[np.cos(a + 0.1), np.sin(a + 0.1)]]),
                         rng.uniform(-35, 35, (20, 4))])
    w = rng.choice([1e-3, 0.05, 1.0], size=(len(centres), 1))
    lo, hi = centres - w / 2, centres + w / 2
    pts = rng.uniform(lo, hi)
    with mpmath.workdps(50):
        vals = [exact_f(*[mpmath.mpf(float(t)) for t in p]) for p in pts]
    for i, v in enumerate(vals):  # a claim just below a value f takes on the box: refused
        claim = float(v) * (1 - 1e-12)
        assert not VertexTest(f, Q, claim).proves(lo[[i]], hi[[i]])[0]
    up = engine(lo, hi)
    agree = [VertexTest(f, Q, float(u) * (1 + 1e-9)).proves(lo[[i]], hi[[i]])[0]
             for i, u in enumerate(up)]
    assert all(agree)  # the engine's bound, a hair above, re-proves on every box


def test_inf_or_another_shape_is_refused_by_the_engine():
    r = Region((x, y), ([-1.0, -1.0], [1.0, 1.0]), x**2 + y**2 <= 1)
    with pytest.raises(ArgumentError, match="vertex"):
        bound_inf(sp.sqrt(x**2 + y**2), r, max_boxes=10, vertex=True)
    with pytest.raises(ArgumentError, match="vertex"):
        bound_sup(x * y, r, max_boxes=10, vertex=True)


def _replays_and_refuses(spec_expr, region, b, tree):
    res = replay_tree(tree, [spec_expr], region, b.upper)
    assert res.ok, res.message
    # a claim below the witness value (a value f takes in the region) is false: refused, even
    # with the replay's refinement and the disc-cut vertex test
    claim = b.lower * (1 - 1e-9)
    worse = replay_tree(tree, [spec_expr], region, claim)
    assert not worse.ok and "does not re-prove" in worse.message
    return res


def test_a_small_vertex_tree_replays_and_a_stronger_claim_is_refused():
    f = _eq34_form()
    q0, q1 = sp.Matrix(Q[:2]), sp.Matrix(Q[2:])
    region = Region(Q, ([-41.0] * 4, [41.0] * 4),
                    sp.And(1681 - q0.dot(q0) >= 4, 1681 - q1.dot(q1) >= 4,
                           (q0 - q1).dot(q0 - q1) - 16 >= 4))
    out = {}
    for vertex in (False, True):
        b = certify_module._widen_sound_side(bound_sup(
            f, region, max_boxes=600, gap=1e-9, split="absolute", vertex=vertex, n_starts=1))
        out[vertex] = b, read_tree(json.loads(json.dumps(coarsen(b.proof, region, f,
                                                                 b.sound).to_dict())))
    assert out[True][0].upper < out[False][0].upper
    res = _replays_and_refuses(f, region, *out[True])
    # every leaf decided on the fast path, where the vertex test is (without it, 16 of these
    # 159 leaves need the arb refinement)
    assert res.n_fast == res.n_leaves and res.n_refined == 0


@pytest.fixture(scope="module")
def fig3_trees():
    ws = load_scenario("paper-fig3")
    c = ws.certification
    p = prepare(ws)
    (spec,) = [s for s in paper_quantities(p, delta=exact(c.delta, "delta"),
                                           epsilon=exact(c.epsilon, "epsilon"))
               if s.name == "sup_grad_beta_over_beta"]
    out = {}
    for vertex in (False, True):
        opts = SearchOptions(budget_s=3000, max_boxes=3000, gap=1e-9, seed=c.seed,
                             split="smear", centered=True, vertex=vertex)
        b = certify_module._widen_sound_side(bound_sup(spec.expr, spec.region, options=opts))
        tree = read_tree(json.loads(json.dumps(coarsen(b.proof, spec.region, spec.expr,
                                                       b.sound).to_dict())))
        out[vertex] = (b, tree)
    return spec, out


@pytest.mark.slow
def test_paper_fig3_vertex_tree_replays_and_a_stronger_claim_is_refused(fig3_trees):
    spec, out = fig3_trees
    (b0, _), (b, tree) = out[False], out[True]
    assert b.upper < b0.upper  # the vertex bound tightens the sound side at equal boxes
    _replays_and_refuses(spec.expr, spec.region, b, tree)

