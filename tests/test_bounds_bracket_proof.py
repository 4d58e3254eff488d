"""Brackets and proof trees: validation, JSON round trips, tree structure checks."""

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from canav_verify.bounds.bracket import Bracket
from canav_verify.bounds.proof import (
    BOUNDED,
    OUTSIDE,
    ProofTree,
    TreeStructureError,
    split_point,
)
from canav_verify.errors import ArgumentError, CanavError


def _bracket(**kw):
    base = dict(kind="sup", region="F3", lower=1.0, upper=2.0,
                witness={"q0x": 1.0, "q0y": 2.0, "q1x": 3.0, "q1y": 4.0, "xx": 5.0, "xy": 6.0},
                method="interval-bnb", boxes=10, seconds=0.5, status="budget")
    base.update(kw)
    return Bracket(**base)


def test_bracket_fields_and_helpers():
    b = _bracket()
    assert b.sound == 2.0 and b.witness_value == 1.0
    assert b.gap == 1.0 and b.relative_gap == pytest.approx(0.5)
    assert b.witness_q() == [[1.0, 2.0], [3.0, 4.0]]
    assert b.witness_x() == [5.0, 6.0]
    i = _bracket(kind="inf")
    assert i.sound == 1.0 and i.witness_value == 2.0
    with pytest.raises(TypeError):
        b.witness["q0x"] = 0.0  # read-only


@pytest.mark.parametrize("kw, word", [
    (dict(kind="max"), "kind"),
    (dict(status="done"), "status"),
    (dict(lower=3.0), "lower"),
    (dict(upper=math.nan), "NaN"),
])
def test_bracket_rejects_bad_values(kw, word):
    with pytest.raises(ArgumentError, match=word):
        _bracket(**kw)
    assert issubclass(ArgumentError, CanavError)


def test_bracket_json_infinities_and_offset():
    b = _bracket(upper=math.inf)
    d = b.to_dict(offset=(10.0, 20.0))
    assert d["upper"] == "inf" and d["lower"] == 1.0
    assert d["witness"] == {"q": [[11.0, 22.0], [13.0, 24.0]], "x": [15.0, 26.0]}
    assert set(d) == {"kind", "region", "lower", "upper", "witness", "method", "boxes",
                      "seconds", "status", "transform"}
    assert d["transform"] is None
    text = json.dumps(d, allow_nan=False)
    back = Bracket.from_dict(json.loads(text), offset=(10.0, 20.0))
    assert back == b
    assert b.gap == math.inf


def test_empty_bracket_convention():
    e = Bracket(kind="sup", region="R", lower=-math.inf, upper=-math.inf, witness=None,
                method="interval-bnb", boxes=3, seconds=0.0, status="empty-region")
    assert e.gap == 0.0
    d = e.to_dict()
    assert d["lower"] == d["upper"] == "-inf" and d["witness"] is None


def _manual_tree():
    # root [0,4]x[0,2]; split 0: box 0 on dim 0 -> 1=[0,2]x[0,2], 2=[2,4]x[0,2];
    # split 1: box 2 on dim 1 -> 3=[2,4]x[0,1], 4=[2,4]x[1,2]. Leaves 1, 3, 4.
    return ProofTree(kind="sup", bound=1.5, symbols=("a", "b"), root_lo=[0.0, 0.0],
                     root_hi=[4.0, 2.0], split_parent=[0, 2], split_dim=[0, 1],
                     leaf_codes=[BOUNDED, OUTSIDE, BOUNDED])


def test_tree_rebuilds_boxes_exactly():
    t = _manual_tree()
    assert t.n_leaves == 3 and list(t.leaf_ids()) == [1, 3, 4]
    lo, hi, codes = t.leaves()
    assert lo.tolist() == [[0, 0], [2, 0], [2, 1]]
    assert hi.tolist() == [[2, 2], [4, 1], [4, 2]]
    assert codes.tolist() == [1, 0, 1]


def test_tree_json_round_trip_is_exact_and_deterministic():
    t = _manual_tree()
    d = t.to_dict()
    text = json.dumps(d, sort_keys=True)
    assert text == json.dumps(_manual_tree().to_dict(), sort_keys=True)
    back = ProofTree.from_dict(json.loads(text))
    assert back == t
    # exact floats survive, including ones without a short decimal form
    t2 = ProofTree(kind="inf", bound=0.1 + 0.2, symbols=("a",), root_lo=[math.pi],
                   root_hi=[4.0], split_parent=[], split_dim=[], leaf_codes=[1])
    assert ProofTree.from_dict(json.loads(json.dumps(t2.to_dict()))) == t2


@pytest.mark.parametrize("parent, dim, codes, word", [
    ([0, 0], [0, 1], [1, 1, 1], "more than once"),
    ([0, 5], [0, 1], [1, 1, 1], "does not exist"),
    ([0, 2], [0, 7], [1, 1, 1], "dimension"),
])
def test_tree_rejects_broken_split_records(parent, dim, codes, word):
    t = ProofTree(kind="sup", bound=1.0, symbols=("a", "b"), root_lo=[0.0, 0.0],
                  root_hi=[1.0, 1.0], split_parent=parent, split_dim=dim, leaf_codes=codes)
    with pytest.raises(TreeStructureError, match=word):
        t.leaves()


def test_tree_rejects_wrong_claim_count():
    with pytest.raises(TreeStructureError, match="leaves"):
        ProofTree(kind="sup", bound=1.0, symbols=("a",), root_lo=[0.0], root_hi=[1.0],
                  split_parent=[0], split_dim=[0], leaf_codes=[1])
    d = _manual_tree().to_dict()
    d["n_splits"] = 1
    with pytest.raises(TreeStructureError):
        ProofTree.from_dict(d)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 10_000), st.integers(0, 2)), min_size=0, max_size=60),
       st.floats(-1e6, 1e6), st.floats(1e-6, 1e6))
def test_random_trees_partition_the_root(choices, a, w):
    """Any tree grown by splitting existing leaves partitions its root: volumes add up and a
    random point lies in exactly one leaf (up to shared faces)."""
    lo0 = np.array([a, -1.0, 0.0])
    hi0 = lo0 + np.array([w, 2.0, 3.0])
    leaves = [0]
    parent, dim = [], []
    for k, (pick, j) in enumerate(choices):
        p = leaves.pop(pick % len(leaves))
        parent.append(p)
        dim.append(j)
        leaves += [2 * k + 1, 2 * k + 2]
    t = ProofTree(kind="sup", bound=0.0, symbols=("a", "b", "c"), root_lo=lo0, root_hi=hi0,
                  split_parent=parent, split_dim=dim, leaf_codes=[1] * (len(parent) + 1))
    lo, hi, _ = t.leaves()
    assert sorted(t.leaf_ids().tolist()) == sorted(leaves)
    vol = np.prod((hi - lo) / (hi0 - lo0), axis=1).sum()
    assert vol == pytest.approx(1.0, rel=1e-9)
    rng = np.random.default_rng(len(choices))
    p = rng.uniform(lo0, hi0)
    inside = np.all((lo <= p) & (p <= hi), axis=1)
    assert inside.sum() >= 1
    assert ProofTree.from_dict(json.loads(json.dumps(t.to_dict()))) == t


def test_split_point_is_inside_and_matches_formula():
    lo = np.array([0.0, 1.0, -3.0, 1e300])
    hi = np.array([1.0, np.nextafter(1.0, 2.0), 5.0, 1.7e308])
    m = split_point(lo, hi)
    assert np.all((lo <= m) & (m <= hi))
    assert m[0] == 0.5 and m[2] == 1.0
