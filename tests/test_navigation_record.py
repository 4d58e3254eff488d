"""The navigation record's format (canav_verify.navigation.record): format 2 and format 1.

Known answers: a tree written and read back is the same tree in either format; the boxes
rebuilt from the split record, a batch at a time, are those of an independent recursive
construction; a format-1 record (written here with the old encoding) still re-checks; the
search records integer vectors and proves each claim with exactly that vector, so the arb
re-check of a record (which uses the recorded vector) accepts it; records with an altered
vector, box or claim, or more values than the tree has room for, are rejected.
"""

from __future__ import annotations

import base64
import copy
import zlib

import numpy as np
import pytest
from nav_worlds import world_toml

from canav_verify.checker.navigation_replay import recheck_navigation
from canav_verify.errors import ArgumentError
from canav_verify.navigation import record
from canav_verify.navigation.prover import prove_navigation
from canav_verify.navigation.record import (
    NO_CRITICAL,
    OUTSIDE,
    RADIAL,
    SADDLES,
    NavigationTree,
    pack_field,
    rebuild_boxes,
    record_vectors,
)
from canav_verify.pipeline import prepare
from canav_verify.workspace import loads_workspace

WORLD = world_toml(name="record-test", robots=[(-5.0, 0.0)], obstacles=[((-2.0, 4.0), 1.0)],
                   description="one robot, one obstacle")


@pytest.fixture(scope="module")
def proved():
    p = prepare(loads_workspace(WORLD))
    r = prove_navigation(p, kappa=4.0, delta=0.5, budget_s=120, max_boxes=200_000)
    assert r.verdict == "holds"
    return p, r


def _random_tree(rng, n, dim=4, monotone=False):
    """A random valid tree (splits numbered in a random order unless ``monotone``)."""
    queue, parents = [0], []
    while len(parents) < n:
        node = queue.pop(0 if monotone else int(rng.integers(len(queue))))
        if monotone and queue and rng.random() < 0.3:
            continue  # a leaf (breadth first: the splits stay in increasing id)
        k = len(parents)
        parents.append(node)
        queue += [2 * k + 1, 2 * k + 2]
    leaves = n + 1
    codes = rng.choice([OUTSIDE, NO_CRITICAL, RADIAL, SADDLES[0], SADDLES[3]], size=leaves)
    nv = int(np.count_nonzero((codes == NO_CRITICAL) | np.isin(codes, SADDLES)))
    nr = int(np.count_nonzero(codes == RADIAL))
    return NavigationTree(
        dim=dim, root_lo=-rng.uniform(1, 2, dim), root_hi=rng.uniform(1, 2, dim),
        split_parent=parents, split_dim=rng.integers(0, dim, n), claims=codes,
        constraint=rng.integers(0, 3, int(np.count_nonzero(codes == OUTSIDE))),
        vectors=rng.normal(size=(nv, dim - 2)), masks=rng.integers(0, 4, nv + nr),
        radial=rng.choice([-1, 1], nr))


def _recursive_boxes(tree):
    """Every leaf box, by recursion from the root (independent of rebuild_boxes)."""
    split = {int(p): k for k, p in enumerate(tree.split_parent)}
    out = {}

    def walk(i, lo, hi):
        if i not in split:
            out[i] = (lo, hi)
            return
        k = split[i]
        j = int(tree.split_dim[k])
        m = lo[j] + (hi[j] - lo[j]) / 2.0
        h1, l2 = hi.copy(), lo.copy()
        h1[j], l2[j] = m, m
        walk(2 * k + 1, lo, h1)
        walk(2 * k + 2, l2, hi)

    walk(0, tree.root_lo.copy(), tree.root_hi.copy())
    ids = sorted(out)
    return (np.array([out[i][0] for i in ids]), np.array([out[i][1] for i in ids]),
            np.array(ids))


def _same(a, b):
    for f in ("dim", "root_lo", "root_hi", "split_parent", "split_dim", "claims",
              "constraint", "vectors", "masks", "radial"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f


@pytest.mark.parametrize("monotone", [True, False])
def test_format_2_round_trip_and_rebuilt_boxes(monotone):
    rng = np.random.default_rng(3 + monotone)
    t = _random_tree(rng, 300, monotone=monotone)
    d = t.to_dict()
    assert d["format"] == record.FORMAT
    assert ("split_nodes" in d) == monotone and ("split_parent" in d) != monotone
    assert d["vector_dtype"] == "<f8"  # random normals: only float64 holds them
    back = NavigationTree.from_dict(d)
    _same(t, back)
    lo, hi, ids = _recursive_boxes(t)
    blo, bhi, bids = back.boxes()
    assert np.array_equal(ids, bids) and np.array_equal(lo, blo) and np.array_equal(hi, bhi)
    sel = back.claims == OUTSIDE
    slo, shi, sids = back.boxes(sel)
    assert np.array_equal(sids, ids[sel]) and np.array_equal(slo, lo[sel])
    assert np.array_equal(shi, hi[sel])
    # a batch at a time: the same boxes and the same rows of data
    parts = list(back.leaf_batches(size=17))
    assert np.array_equal(np.concatenate([p.lo for p in parts]), lo)
    assert np.array_equal(np.concatenate([p.vectors for p in parts]), t.vectors)
    assert np.array_equal(np.concatenate([p.masks for p in parts]), t.masks)
    assert np.array_equal(np.concatenate([p.constraint for p in parts]), t.constraint)
    assert np.array_equal(np.concatenate([p.radial for p in parts]), t.radial)


def _format_1(t):
    """The old encoding, written independently of record.py: raw base64 arrays."""
    def b64(a, dt):
        return base64.b64encode(np.asarray(a).astype(dt).tobytes()).decode()
    return {"format": "canav-navigation/1", "dim": t.dim,
            "root": {"lo": [float(v).hex() for v in t.root_lo],
                     "hi": [float(v).hex() for v in t.root_hi]},
            "n_splits": int(t.split_parent.size), "split_parent": b64(t.split_parent, "<i4"),
            "split_dim": b64(t.split_dim, "u1"), "claims": b64(t.claims, "u1"),
            "constraint": b64(t.constraint, "u1"), "vectors": b64(t.vectors, "<f8"),
            "masks": b64(t.masks, "<u4"), "radial": b64(t.radial, "i1")}


def test_format_1_is_still_read_and_re_checked(proved):
    p, r = proved
    t = NavigationTree.from_dict(r.record["tree"])
    old = _format_1(t)
    _same(NavigationTree.from_dict(old), t)
    assert recheck_navigation({**r.record, "tree": old}, p) == []


@pytest.mark.parametrize(("values", "dtype"), [
    ([[127.0, -3.0], [0.0, 1.0]], "i1"),
    ([[128.0, 0.0]], "<f4"),
    ([[0.5, -0.25]], "<f4"),
    ([[0.1, 1.0]], "<f8")])
def test_vectors_are_written_in_the_narrowest_exact_type(values, dtype):
    t = NavigationTree(dim=4, root_lo=[0] * 4, root_hi=[1] * 4, split_parent=[0],
                       split_dim=[0], claims=[NO_CRITICAL] * 2 if len(values) == 2 else
                       [NO_CRITICAL, OUTSIDE], constraint=[] if len(values) == 2 else [1],
                       vectors=values, masks=[0] * len(values), radial=[])
    d = t.to_dict()
    assert d["vector_dtype"] == dtype
    assert np.array_equal(NavigationTree.from_dict(d).vectors, np.asarray(values))


def test_record_vectors_grid():
    U = np.array([[0.3, -0.6, 0.0], [1e-9, 2e-9, -4e-9], [0.0, 0.0, 0.0], [np.nan, 1.0, 0.0]])
    R = record_vectors(U)
    assert np.array_equal(R[0], [64.0, -127.0, 0.0])  # round(127 * 0.5) = 64 (half to even)
    assert np.array_equal(R[1], [32.0, 64.0, -127.0])
    assert np.array_equal(R[2], [0.0] * 3) and np.array_equal(R[3], [0.0] * 3)
    assert not np.any((R == 0) & np.signbit(R))  # no -0.0


def test_the_search_proves_each_claim_with_the_recorded_vector(proved):
    """Every vector of the record is on the int8 grid (one byte per component), and the arb
    re-check, which re-proves each leaf with exactly the recorded vector, accepts every one."""
    p, r = proved
    d = r.record["tree"]
    assert d["vector_dtype"] == "i1" and "split_nodes" in d
    t = NavigationTree.from_dict(d)
    v = t.vectors
    assert v.shape[0] > 100
    assert np.all(v == np.rint(v)) and np.abs(v).max() == 127
    assert np.array_equal(record_vectors(v[np.abs(v).max(axis=1) == 127]),
                          v[np.abs(v).max(axis=1) == 127])  # already on the grid
    assert np.all(np.abs(v).max(axis=1) > 0)
    assert recheck_navigation(r.record, p, arith="arb") == []


def _reproves(problems):
    return any("does not re-prove" in s for s in problems)


def test_tampering_with_a_format_2_record_is_rejected(proved):
    p, r = proved
    rec = r.record
    t = NavigationTree.from_dict(rec["tree"])
    leaf = int(np.flatnonzero(t.claims == NO_CRITICAL)[0])
    row = int(np.count_nonzero((t.claims[:leaf] == NO_CRITICAL)
                               | np.isin(t.claims[:leaf], SADDLES)))
    v = t.vectors.copy()
    v[row] = -v[row]
    bad = {**rec, "tree": pack_field(rec["tree"], "vectors", v)}
    assert _reproves(recheck_navigation(bad, p, max_failures=1))
    # a box: a split along another side (the leaf boxes change, their claims do not hold)
    sd = t.split_dim.copy()
    sd[:8] = (sd[:8] + 1) % t.dim
    assert _reproves(recheck_navigation({**rec, "tree": pack_field(rec["tree"], "split_dim",
                                                                   sd)}, p, max_failures=1))
    # a claim: an outside leaf declared with another constraint
    c = t.constraint.copy()
    c[:] = (c + 1) % 3
    assert _reproves(recheck_navigation(
        {**rec, "tree": pack_field(rec["tree"], "constraint", c)}, p, max_failures=1))


def test_malformed_format_2_records_are_rejected(proved):
    p, r = proved
    d = r.record["tree"]
    t = NavigationTree.from_dict(d)
    # more claims than leaves: refused while decompressing (at most n + 1 values are read)
    more = pack_field(d, "claims", np.concatenate([t.claims, t.claims]))
    with pytest.raises(ArgumentError, match="claims"):
        NavigationTree.from_dict(more)
    # a highly compressible bomb is not inflated beyond the tree's size
    bomb = dict(d, claims=base64.b64encode(zlib.compress(bytes(10**7), 9)).decode())
    with pytest.raises(ArgumentError, match="claims"):
        NavigationTree.from_dict(bomb)
    bad = copy.deepcopy(d)
    bad["vectors"] = "not base64!"
    assert recheck_navigation({**r.record, "tree": bad}, p)[0].startswith("tree:")
    for n in (d["n_splits"] + 1, d["n_splits"] - 1, 2**31 - 2):  # not the bits recorded
        bad = dict(d, n_splits=n)
        assert recheck_navigation({**r.record, "tree": bad}, p)[0].startswith("tree:")


def test_rebuild_boxes_of_any_ids():
    rng = np.random.default_rng(7)
    t = _random_tree(rng, 120, monotone=True)
    lo, hi, ids = _recursive_boxes(t)
    pick = np.sort(rng.choice(ids.size, 25, replace=False))
    blo, bhi = rebuild_boxes(t.root_lo, t.root_hi, t.split_parent, t.split_dim, ids[pick])
    assert np.array_equal(blo, lo[pick]) and np.array_equal(bhi, hi[pick])
    root = rebuild_boxes(t.root_lo, t.root_hi, t.split_parent, t.split_dim, [0, 0])
    assert np.array_equal(root[0], [t.root_lo] * 2)
