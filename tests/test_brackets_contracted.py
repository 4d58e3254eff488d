"""Issues 16 and 21: certify's contracted runs, as certify records them, re-prove in the checker,
and tampered contraction records are refused.

The bracket is ref-one-robot-empty's ``sup_J`` over F3 (the fast rerun test's quantity), bounded
by certify's own run list with contraction and coarsened as certify writes it. The tampering is
judged by the checker's own reader and replay (:mod:`canav_verify.checker`), not by the engine.
"""

from __future__ import annotations

import base64
import json

import numpy as np
import pytest
import sympy as sp
from flint import arb

from canav_verify.bounds import _compile
from canav_verify.bounds.bracket import certificate_status
from canav_verify.bounds.coarsen import coarsen
from canav_verify.bounds.engine import bound_sup
from canav_verify.bounds.options import SearchOptions
from canav_verify.certificates import certify as certify_module
from canav_verify.certificates.quantities import ENGINE_OPTIONS, paper_quantities
from canav_verify.checker.arb_endpoints import ArbInterval
from canav_verify.checker.contract import _Arb, _conjuncts
from canav_verify.checker.leaf_replay import replay_tree
from canav_verify.checker.tree_reader import TreeError, read_tree
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario
from canav_verify.symbolic.spec import exact

BOXES = 3000


def _sup_J():
    """ref-one-robot-empty's sup_J over F3 (with its exact forms), as certify builds it."""
    ws = load_scenario("ref-one-robot-empty")
    c = ws.certification
    p = prepare(ws)
    delta, eps = exact(c.delta, "delta"), exact(c.epsilon, "epsilon")
    (spec,) = [s for s in paper_quantities(p, delta=delta, epsilon=eps) if s.name == "sup_J"]
    return spec, c


@pytest.fixture(scope="module")
def contracted():
    """sup_J bounded by a ``contracted`` run, kept, widened and coarsened as certify does, and
    its recorded tree (JSON form)."""
    spec, c = _sup_J()
    opts = SearchOptions(budget_s=3000, max_boxes=BOXES, gap=1e-9, seed=c.seed,
                         split="absolute", contract=True)
    b = certify_module._best_of([bound_sup(spec.expr, spec.region, options=opts)],
                                ["contracted"])
    b = certify_module._widen_sound_side(b)
    tree = coarsen(b.proof, spec.region, certify_module._last(spec.expr), b.sound)
    return spec, b, tree.to_dict()


def test_run_kinds_are_known():
    flags = {f for runs in ENGINE_OPTIONS.values() for k in runs for f in k.split("+")}
    assert flags <= {"original", "centered", "contracted", "smear", "cut", "pattern", "log",
                     "vertex", "taylor", "rotation", "seeded"}
    assert all("centered" in k.split("+") for runs in ENGINE_OPTIONS.values() for k in runs
               if "smear" in k.split("+"))  # the smear split needs the gradient enclosures
    assert all("contracted" in k.split("+") for runs in ENGINE_OPTIONS.values() for k in runs
               if {"cut", "pattern"} & set(k.split("+")))  # both act on the contractor's cut


def test_a_contracted_certify_bracket_replays(contracted):
    spec, b, d = contracted
    assert "contraction" in certify_module._source(spec, spec.expr, b)
    tree = read_tree(json.loads(json.dumps(d)))
    assert tree.contractions[0].size > 0  # the tree does rely on contractions
    res = replay_tree(tree, [certify_module._last(spec.expr)], spec.region, b.upper)
    assert res.ok, res.message
    assert res.n_contractions == tree.contractions[0].size


def _rows(a) -> str:
    return base64.b64encode(np.ascontiguousarray(a, "<f8").tobytes()).decode("ascii")


def _ids(a) -> str:
    return base64.b64encode(np.ascontiguousarray(a, "<i4").tobytes()).decode("ascii")


def test_records_that_hide_the_points_beyond_a_false_claim_are_refused(contracted):
    """A claim just below the witness side is false (the witness is a feasible point above
    it). Emptying, by contraction records, every leaf whose enclosure exceeds the claim lets
    the leaves pass; the removed slabs hold region points beyond the claim (the witness among
    them), and the checker refuses the records."""
    spec, b, d = contracted
    claim = b.lower - 1e-6 * abs(b.lower)
    tree = read_tree(d)
    f = certify_module._last(spec.expr)
    assert not replay_tree(tree, [f], spec.region, claim).ok  # the false claim alone fails
    E = _compile.interval_evaluator(spec.region.symbols, [f])
    live = ~np.isnan(tree.leaf_lo[:, 0])
    _, hi = E(np.where(live[:, None], tree.leaf_lo, 0.0), np.where(live[:, None], tree.leaf_hi,
                                                                    0.0))
    _, out = spec.region.classify(tree.leaf_lo[live], tree.leaf_hi[live])
    bad = np.zeros(tree.n_leaves, bool)
    bad[np.flatnonzero(live)[~out]] = hi[live][~out, 0] > claim
    assert bad.any()
    ids, lo, hi_ = (a.copy() for a in (tree.contractions[0], tree.contractions[3],
                                      tree.contractions[4]))
    rows = {int(i): (lo[k], hi_[k]) for k, i in enumerate(ids)}
    nan = np.full(len(spec.region.names), np.nan)
    for i in tree.leaf_ids[bad]:
        rows[int(i)] = (nan, nan)
    keys = sorted(rows)
    forged = {**d, "bound": float(claim).hex(), "contractions": {
        "ids": _ids(np.array(keys)), "lo": _rows(np.array([rows[k][0] for k in keys])),
        "hi": _rows(np.array([rows[k][1] for k in keys]))}}
    t2 = read_tree(forged)
    res = replay_tree(t2, [f], spec.region, claim)
    assert not res.ok and "contraction" in res.message


def test_a_contracted_box_outside_its_box_is_refused(contracted):
    _, _, d = contracted
    tree = read_tree(d)
    ids, pre_lo, pre_hi, lo, hi = tree.contractions
    k = int(np.flatnonzero(~np.isnan(lo[:, 0]))[0])
    lo, hi = lo.copy(), hi.copy()
    lo[k] = pre_lo[k] - 1.0  # the "contracted" box reaches beyond the box it replaces
    forged = {**d, "contractions": {**d["contractions"], "lo": _rows(lo)}}
    with pytest.raises(TreeError, match="contracted inside"):
        read_tree(forged)


def test_a_contracted_bracket_is_reproduced_byte_for_byte():
    """Fast representative of the rerun test with contraction: twice, byte for byte."""
    spec, _ = _sup_J()
    texts = []
    for _ in range(2):
        b = bound_sup(spec.expr, spec.region, max_boxes=400, budget_s=3000, gap=1e-9,
                      contract=True)
        d = {**b.to_dict(), "seconds": 0.0, "status": certificate_status(b)}
        texts.append(json.dumps(d) + json.dumps(b.proof.to_dict()))
    assert texts[0] == texts[1] and '"contractions"' in texts[0]


def test_a_centred_contracted_smear_run_is_reproduced_byte_for_byte_and_replays(monkeypatch):
    """certify's former run for sup_beta (centred, contracted, smear split), twice, byte for
    byte; its tree re-proves in the checker (records by the directed HC4, leaves on the fast
    path)."""
    spec, c = _sup_J()
    ws = load_scenario("ref-one-robot-empty")
    p = prepare(ws)
    (beta,) = [s for s in paper_quantities(p, delta=exact(c.delta, "delta"),
                                           epsilon=exact(c.epsilon, "epsilon"))
               if s.name == "sup_beta"]
    monkeypatch.setitem(ENGINE_OPTIONS, "sup_beta", ("centered+contracted+smear",))
    opts = SearchOptions(budget_s=3000, max_boxes=600, gap=1e-9, seed=c.seed, split="absolute")
    texts, b = [], None
    for _ in range(2):
        (b,), kinds = certify_module._runs(bound_sup, beta.expr, beta, opts)
        d = {**b.to_dict(), "seconds": 0.0, "status": certificate_status(b)}
        texts.append(json.dumps(d) + json.dumps(b.proof.to_dict()))
    assert texts[0] == texts[1] and kinds == ["centered+contracted+smear"]
    assert "smear" in certify_module._source(beta, beta.expr, certify_module._best_of(
        [b], kinds))
    b = certify_module._widen_sound_side(b)
    tree = read_tree(json.loads(json.dumps(coarsen(b.proof, beta.region, beta.expr,
                                                   b.sound).to_dict())))
    res = replay_tree(tree, [beta.expr], beta.region, b.upper)
    assert res.ok and res.n_contractions > 0 and res.n_hc4_arb == 0, res


def test_a_contracted_run_the_checker_could_not_afford_is_rerun_without(monkeypatch):
    """Over certify.MAX_CONTRACTIONS records (here 1) the contracted run is replaced by the same
    run without contraction, and the message says why; under it, it is kept."""
    spec, c = _sup_J()
    monkeypatch.setitem(ENGINE_OPTIONS, "sup_J", ("contracted",))
    opts = SearchOptions(budget_s=3000, max_boxes=400, gap=1e-3, seed=c.seed, split="absolute")
    monkeypatch.setattr(certify_module, "MAX_CONTRACTIONS", 1)
    (b,), kinds = certify_module._runs(bound_sup, spec.expr, spec, opts)
    assert kinds == ["original"] and b.proof.contract_ids.size == 0
    assert "contraction records" in b.message and "rerun without" in b.message
    monkeypatch.setattr(certify_module, "MAX_CONTRACTIONS", 10**9)
    monkeypatch.setattr(certify_module, "_replayable", lambda b: True)
    (b,), kinds = certify_module._runs(bound_sup, spec.expr, spec, opts)
    assert kinds == ["contracted"] and b.proof.contract_ids.size > 0


def test_the_checker_shares_a_constraint_node_with_the_objective():
    """paper-fig3's sup_J records emptied boxes by the cut plus ``||q_0 - q_1||^2 >= 20``: the
    constraint's ``||q_0 - q_1||^2`` (without its constant) is the node under the objective's
    square root. Here ``f = Max(0, 8 - r)^3 <= (8 - sqrt 20)^3 < 45`` on the region, so the
    checker's HC4 must empty the whole box under the cut ``f >= 100`` (it did not when the
    constant kept the two nodes apart), and not under ``f >= 40`` (``f > 44`` at ``r^2 = 20``)."""
    a, b, c, d = syms = sp.symbols("a b c d", real=True)
    r2 = (a - c) ** 2 + (b - d) ** 2
    f = sp.Max(0, 8 - sp.sqrt(r2)) ** 3
    for cut, emptied in ((100.0, True), (40.0, False)):
        box = [ArbInterval.from_floats(-10.0, 10.0) for _ in syms]
        got = _Arb(syms).contract(box, _conjuncts(r2 - 20 >= 0) + [(f, arb(cut), None)])
        assert (got is None) is emptied


def test_a_pattern_run_with_the_raised_cut_replays_and_meets_its_level():
    """certify's ``"contracted+pattern"`` run (raised objective cut, pattern witness search):
    the sound side stays at or above the raised cut's level, and the coarsened tree re-proves
    in the checker at that sound side."""
    spec, c = _sup_J()
    opts = SearchOptions(budget_s=3000, max_boxes=BOXES, gap=1e-3, seed=c.seed, split="absolute",
                         contract=True, cut_gap=certify_module.CUT_GAP, pattern=True, n_starts=0)
    b = certify_module._widen_sound_side(certify_module._best_of(
        [bound_sup(spec.expr, spec.region, options=opts)], ["contracted+pattern"]))
    assert b.lower <= b.upper and np.isfinite(b.upper)
    tree = coarsen(b.proof, spec.region, certify_module._last(spec.expr), b.sound)
    res = replay_tree(read_tree(json.loads(json.dumps(tree.to_dict()))),
                      [certify_module._last(spec.expr)], spec.region, b.upper)
    assert res.ok, res.message
