"""The checker's vertex test on the arb-only path (issues 16, 21): ``CANAV_CHECKER_ARITH=arb``
or a failed rounding-mode self-test send every leaf to arb, which has its own vertex test."""

from __future__ import annotations

import json

import pytest

from canav_verify.bounds.coarsen import coarsen
from canav_verify.bounds.engine import bound_sup
from canav_verify.bounds.options import SearchOptions
from canav_verify.certificates import certify as certify_module
from canav_verify.certificates.quantities import paper_quantities
from canav_verify.checker import leaf_replay
from canav_verify.checker.leaf_replay import replay_tree
from canav_verify.checker.tree_reader import read_tree
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario
from canav_verify.symbolic.spec import exact


@pytest.fixture(scope="module")
def fig3_cut_tree():
    """A two-robot record as certify makes it (paper-fig3's run list, a small budget): its
    vertex leaves need the disc-cut vertex test."""
    ws = load_scenario("paper-fig3")
    c = ws.certification
    p = prepare(ws)
    (spec,) = [s for s in paper_quantities(p, delta=exact(c.delta, "delta"),
                                           epsilon=exact(c.epsilon, "epsilon"))
               if s.name == "sup_grad_beta_over_beta"]
    opts = SearchOptions(budget_s=3000, max_boxes=600, gap=1e-9, seed=c.seed,
                         split="smear", centered=True, vertex=True)
    b = certify_module._widen_sound_side(bound_sup(spec.expr, spec.region, options=opts))
    tree = read_tree(json.loads(json.dumps(coarsen(b.proof, spec.region, spec.expr,
                                                   b.sound).to_dict())))
    return spec, b, tree


def test_the_arb_only_path_re_proves_vertex_leaves(fig3_cut_tree, monkeypatch):
    # CANAV_CHECKER_ARITH=arb (or a failed rounding-mode self-test): every leaf goes to arb,
    # which now has its own vertex test (issues 16, 21)
    spec, b, tree = fig3_cut_tree
    monkeypatch.setenv("CANAV_CHECKER_ARITH", "arb")
    res = replay_tree(tree, [spec.expr], spec.region, b.upper, refine_depth=0)
    assert res.ok, res.message
    assert res.n_fast == 0
    # the same leaves without the arb vertex test do not re-prove (without refinement)
    monkeypatch.setattr(leaf_replay._Leaves, "_vertex_arb", lambda self, lo, hi: False)
    assert not replay_tree(tree, [spec.expr], spec.region, b.upper, refine_depth=0).ok
    # and a claim below the witness value is refused on the arb path
    monkeypatch.undo()
    monkeypatch.setenv("CANAV_CHECKER_ARITH", "arb")
    assert not replay_tree(tree, [spec.expr], spec.region, b.lower * (1 - 1e-9)).ok
