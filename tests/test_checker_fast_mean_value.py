"""Issue 16: the checker's fast pass re-proves centred leaves by the mean-value form in directed
rounding (:meth:`canav_verify.checker.leaf_replay._Leaves._mean_value_fast`), so a centred
tree no longer costs a scalar arb mean-value test per leaf.

The tree is paper-fig2's ``sup_beta`` bounded by a short centred run, coarsened as certify
writes it. Both paths accept it and refuse a stronger false claim; every leaf the directed
mean-value test proves, the arb mean-value test proves too (a drift detector for the claim).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from canav_verify.bounds.coarsen import coarsen
from canav_verify.bounds.engine import bound_sup
from canav_verify.bounds.options import SearchOptions
from canav_verify.certificates import certify as certify_module
from canav_verify.certificates.quantities import paper_quantities
from canav_verify.checker import fpu_mode
from canav_verify.checker.leaf_replay import _Leaves, replay_tree
from canav_verify.checker.tree_reader import BOUNDED, read_tree
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario
from canav_verify.symbolic.spec import exact

pytestmark = pytest.mark.skipif(not fpu_mode.available(),
                                reason=f"fast arithmetic off: {fpu_mode.reason()}")


@pytest.fixture(scope="module")
def centred():
    ws = load_scenario("paper-fig2")
    c = ws.certification
    p = prepare(ws)
    (spec,) = [s for s in paper_quantities(p, delta=exact(c.delta, "delta"),
                                           epsilon=exact(c.epsilon, "epsilon"))
               if s.name == "sup_beta"]
    opts = SearchOptions(budget_s=3000, max_boxes=2000, gap=1e-9, seed=c.seed,
                         split="absolute", centered=True)
    b = certify_module._widen_sound_side(bound_sup(spec.expr, spec.region, options=opts))
    tree = read_tree(json.loads(json.dumps(coarsen(b.proof, spec.region, spec.expr,
                                                   b.sound).to_dict())))
    return spec, b, tree


def test_a_centred_tree_replays_on_the_fast_path_and_a_stronger_claim_is_refused(centred):
    spec, b, tree = centred
    fast, slow = (replay_tree(tree, [spec.expr], spec.region, b.upper, arith=a)
                  for a in ("auto", "arb"))
    assert fast.ok and slow.ok, (fast.message, slow.message)
    assert fast.n_fast == tree.n_leaves  # every leaf decided in directed rounding
    # below the witness's value: no sound test proves it (a claim inside the gap may be true,
    # and the checker's Taylor and monotonicity tests, checker.taylor, prove one here)
    claim = b.lower * (1 - 1e-9)
    for arith in ("auto", "arb"):
        res = replay_tree(tree, [spec.expr], spec.region, claim, arith=arith)
        assert not res.ok and "does not re-prove" in res.message


class _Nothing:
    def proves(self, lo, hi):
        return np.zeros(len(lo), bool)


def test_every_leaf_the_directed_mean_value_test_proves_arb_proves_too(centred, monkeypatch):
    spec, b, tree = centred
    leaves = _Leaves("sup", [spec.expr], spec.region, b.upper, tree.multipliers, 0)
    lo, hi = tree.leaf_lo, tree.leaf_hi
    live = ~np.isnan(lo).any(axis=1) & (tree.leaf_codes == BOUNDED)
    by_mv = leaves._mean_value_fast(lo[live], hi[live])
    with monkeypatch.context() as m:  # the natural enclosures alone
        m.setattr(leaves, "_mean_value_fast", lambda lo, hi: np.zeros(len(lo), bool))
        m.setattr(leaves, "taylor", _Nothing())  # nor the Taylor test (checker.taylor)
        natural = leaves.fast(lo, hi, np.where(live, BOUNDED, -1)) & live
    only_mv = np.flatnonzero(live)[by_mv & ~natural[live]]
    assert only_mv.size > 20  # the mean-value form decides leaves the natural one cannot
    for n in only_mv[:40]:
        a, c = tuple(lo[n].tolist()), tuple(hi[n].tolist())
        assert leaves._mean_value("interval", a, c) or leaves._mean_value("ball", a, c)
