"""Independent arb replay: accepts what the engine writes, rejects tightened or broken trees."""

import json
import math

import numpy as np
import pytest
import sympy as sp

from canav_verify.bounds.engine import bound_inf, bound_sup, prove_empty
from canav_verify.bounds.proof import BOUNDED, OUTSIDE, ProofTree
from canav_verify.bounds.region import Region
from canav_verify.bounds.replay import replay
from canav_verify.errors import ArgumentError

x, y = sp.symbols("x y", real=True)
SQ = Region((x, y), ([0.0, 0.0], [1.0, 1.0]), name="unit-square")
HALF = Region((x, y), ([-2.0, -2.0], [2.0, 2.0]), x + y >= 1, name="half-plane")
EMPTY = Region((x, y), ([-2.0, -2.0], [2.0, 2.0]), sp.And(x + y >= 1, x**2 + y**2 < 0.4),
               name="empty")
F_SUP = x * (1 - x) * y
F_INF = x**2 + y**2


@pytest.fixture(scope="module")
def sup_bracket():
    return bound_sup(F_SUP, SQ, gap=1e-4, budget_s=30)


@pytest.fixture(scope="module")
def inf_bracket():
    return bound_inf(F_INF, HALF, gap=1e-4, budget_s=30)


def _rebuilt(tree, **changes):
    d = dict(kind=tree.kind, bound=tree.bound, symbols=tree.symbols, root_lo=tree.root_lo,
             root_hi=tree.root_hi, split_parent=tree.split_parent, split_dim=tree.split_dim,
             leaf_codes=tree.leaf_codes)
    d.update(changes)
    return ProofTree(**d)


def test_replay_accepts_engine_trees(sup_bracket, inf_bracket):
    for b, f, region in ((sup_bracket, F_SUP, SQ), (inf_bracket, F_INF, HALF)):
        r = replay(b.proof, f, region, b.sound)
        assert r.ok, r.message
        assert r.n_leaves == b.proof.n_leaves and r.n_failed == 0 and r.seconds >= 0
    # also after a JSON round trip, as a checker reads it from a certificate
    tree = ProofTree.from_dict(json.loads(json.dumps(sup_bracket.proof.to_dict())))
    assert replay(tree, F_SUP, SQ).ok


def test_replay_accepts_budget_stopped_and_one_robot_trees():
    b = bound_sup(F_SUP, SQ, gap=1e-12, max_boxes=500, budget_s=30)
    assert b.status == "budget" and replay(b.proof, F_SUP, SQ, b.upper).ok
    qx, qy = sp.symbols("q0x q0y", real=True)
    n = sp.sqrt((qx - 4) ** 2 + qy**2)
    region = Region((qx, qy), ([-19.0] * 2, [19.0] * 2),
                    sp.And((n - 3) ** 2 >= sp.Rational(1, 2), qx**2 + qy**2 <= 361), name="one")
    f = sp.sqrt(4 * (n - 3) ** 2)
    b = bound_inf(f, region, gap=1e-2, budget_s=30)
    r = replay(b.proof, f, region, b.lower)
    assert r.ok, r.message
    assert not replay(b.proof, f, region, np.nextafter(b.upper, math.inf), max_failures=1).ok


def test_replay_rejects_a_sup_claim_tightened_by_a_hair(sup_bracket):
    b = sup_bracket
    for claim in (np.nextafter(b.lower, -math.inf), b.lower - 1e-9 * abs(b.lower)):
        r = replay(b.proof, F_SUP, SQ, claim)
        assert not r.ok and r.n_failed >= 1
        assert all(f.claim == "bounded" for f in r.failed)
        # the failing leaves hold the maximiser (1/2, 1)
        assert any(f.lo[0] <= 0.5 <= f.hi[0] and f.hi[1] == 1.0 for f in r.failed)
    # the same through the tree's own bound
    bad = _rebuilt(b.proof, bound=np.nextafter(b.lower, -math.inf))
    assert not replay(bad, F_SUP, SQ).ok


def test_replay_rejects_an_inf_claim_tightened_by_a_hair(inf_bracket):
    b = inf_bracket
    for claim in (np.nextafter(b.upper, math.inf), b.upper + 1e-9 * abs(b.upper)):
        r = replay(b.proof, F_INF, HALF, claim)
        assert not r.ok


def test_replay_rejects_broken_split_records(sup_bracket):
    t = sup_bracket.proof
    parent = t.split_parent.copy()
    parent[-1] = parent[0]  # a box split twice: the leaves no longer partition the root
    r = replay(_rebuilt(t, split_parent=parent), F_SUP, SQ)
    assert not r.ok and "partition" in r.message
    parent = t.split_parent.copy()
    parent[3] = 2 * t.n_splits + 5  # a box that does not exist
    assert not replay(_rebuilt(t, split_parent=parent), F_SUP, SQ).ok
    d = t.to_dict()
    d["n_splits"] -= 1
    with pytest.raises(ArgumentError):
        ProofTree.from_dict(d)
    # a root box smaller than the region's: part of the region is not covered
    r = replay(_rebuilt(t, root_hi=[1.0, 0.5]), F_SUP, SQ)
    assert not r.ok and "root" in r.message


def test_replay_rejects_false_outside_claims(inf_bracket):
    t = inf_bracket.proof
    codes = t.leaf_codes.copy()
    codes[codes == BOUNDED] = OUTSIDE  # claim the feasible leaves are outside
    r = replay(_rebuilt(t, leaf_codes=codes), F_INF, HALF, max_failures=3)
    assert not r.ok and r.n_failed == 3 and all(f.claim == "outside" for f in r.failed)


def test_emptiness_trees_replay_only_on_empty_regions():
    e = prove_empty(EMPTY)
    assert e.empty is True
    assert replay(e.tree, None, EMPTY).ok
    assert not replay(e.tree, None, HALF).ok  # the same tree does not prove HALF empty
    b = bound_inf(F_INF, EMPTY, budget_s=30)
    assert b.status == "empty-region" and replay(b.proof, F_INF, EMPTY, b.lower).ok


def test_replay_precision_and_arguments(sup_bracket):
    assert replay(sup_bracket.proof, F_SUP, SQ, prec=128).ok
    with pytest.raises(ArgumentError, match="prec"):
        replay(sup_bracket.proof, F_SUP, SQ, prec=20)
    with pytest.raises(ArgumentError, match="f_expr"):
        replay(sup_bracket.proof, None, SQ)
    other = Region((y, x), ([0.0, 0.0], [1.0, 1.0]))
    assert not replay(sup_bracket.proof, F_SUP, other).ok


def test_trivial_infinite_claims_replay():
    r = Region((x,), ([-1.0], [1.0]), name="line")
    b = bound_sup(1 / x, r, max_boxes=500, budget_s=30)
    assert b.upper == math.inf
    assert replay(b.proof, 1 / x, r, b.upper).ok
    assert not replay(b.proof, 1 / x, r, 1e6).ok
