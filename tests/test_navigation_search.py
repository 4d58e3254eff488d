"""The NF search's frontier (canav_verify.navigation.search): order, width floor, cap, budgets.

Known answers: the claims and splits depend on the box alone, so an independent depth-first
search that keeps every box finds the leaves the record rebuilds, and the record (numbered
breadth first) does not depend on the batch size or the number of workers; the leaves of any
record tile the root box; only the width floor or a budget leaves a box undecided; a budget too
small to decide anything is inconclusive, with the whole root box undecided.
"""

from __future__ import annotations

import numpy as np
import pytest
from nav_worlds import world_toml

from canav_verify.checker.navigation_replay import _Checker, _leaf_ok, recheck_navigation
from canav_verify.navigation import closing, search
from canav_verify.navigation.evaluators import ClaimEvaluators
from canav_verify.navigation.nf_region import navigation_region
from canav_verify.navigation.prover import prove_navigation
from canav_verify.navigation.record import (
    CLAIM_NAMES,
    SADDLE_ANGULAR,
    UNDECIDED,
    NavigationTree,
)
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario
from canav_verify.workspace import loads_workspace

WORLD = world_toml(name="search-test", robots=[(-5.0, 0.0)],
                   description="one robot, no obstacle")


@pytest.fixture(scope="module")
def one():
    """A one-robot world NF holds on with about 3,500 boxes."""
    p = prepare(loads_workspace(WORLD))
    region = navigation_region(p, delta=0.5)
    return p, ClaimEvaluators(region), region, 4.0, 0.5


def _leaf_set(tree):
    lo, hi, _ = tree.boxes()
    return sorted(zip(map(tuple, lo), map(tuple, hi), tree.claims.tolist(), strict=True))


def _tiles_root(tree, region):
    lo, hi, _ = tree.boxes()
    rlo, rhi = region.root
    w = rhi - rlo
    return float(np.prod((hi - lo) / w, axis=1).sum())


def _reference_leaves(ev, kappa, batch=512):
    """An independent search: depth first, every open box stored with its corners, no record;
    the leaves as ``(lo, hi, claim)``."""
    rlo, rhi = (np.asarray(r, dtype=float) for r in ev.region.root)
    stack, leaves = [(rlo, rhi)], []
    sw = 0.05 * float(np.max(rhi - rlo))
    while stack:
        part, stack = stack[-batch:], stack[:-batch]
        lo = np.array([b[0] for b in part])
        hi = np.array([b[1] for b in part])
        cl = closing.close_batch(ev, lo, hi, kappa, saddle_width=sw)
        op = cl.code == closing.OPEN
        leaves += [(tuple(a), tuple(b), int(c)) for a, b, c in
                   zip(lo[~op], hi[~op], cl.code[~op], strict=True)]
        j = closing.smear_dims(ev, lo[op], hi[op], kappa)
        for a, b, d in zip(lo[op], hi[op], j, strict=True):
            m = a[d] + (b[d] - a[d]) / 2.0
            b1, a2 = b.copy(), a.copy()
            b1[d], a2[d] = m, m
            stack += [(a, b1), (a2, b)]
    return sorted(leaves)


def test_the_record_holds_the_leaves_of_an_independent_depth_first_search(one):
    """Known answer: the claims and splits depend on the box alone, so a depth-first search
    that keeps every box finds the same leaves as the record's rebuilt boxes."""
    _, ev, region, kappa, _ = one
    out = search.run_search(ev, kappa, max_boxes=10**7, budget_s=600.0)
    assert not out.exhausted and out.undecided == 0.0 and out.stopped == ""
    assert _leaf_set(out.tree) == _reference_leaves(ev, kappa)
    assert _tiles_root(out.tree, region) == pytest.approx(1.0, rel=1e-12)
    # breadth first: the splits cut boxes in increasing id (one bit per box in the record)
    assert np.all(np.diff(out.tree.split_parent) > 0)
    assert "split_nodes" in out.tree.to_dict()


@pytest.mark.parametrize("batch", [50, 999])
def test_the_record_does_not_depend_on_the_batch_size(one, monkeypatch, batch):
    """A small batch (few boxes examined at once) gives the same record, byte for byte, as the
    default batch, and gives up nothing."""
    _, ev, _, kappa, _ = one
    ref = search.run_search(ev, kappa, max_boxes=10**7, budget_s=600.0)
    monkeypatch.setattr(search, "BATCH", batch)
    seen = []
    out = search.run_search(ev, kappa, max_boxes=10**7, budget_s=600.0,
                            progress=lambda done, n_open: seen.append(n_open))
    assert not out.exhausted and out.floored == 0 and out.tree.counts()["undecided"] == 0
    assert out.boxes == ref.boxes
    assert out.tree.to_dict() == ref.tree.to_dict()
    assert seen[-1] == 0 and len(seen) >= ref.boxes // batch


def test_width_floor_gives_up_small_boxes_and_covers_the_rest(one):
    _, ev, region, kappa, _ = one
    floor = 2.0 ** -3
    out = search.run_search(ev, kappa, max_boxes=10**7, budget_s=600.0, floor=floor)
    w = region.root[1] - region.root[0]
    assert out.exhausted and out.floored > 0 and out.stopped == ""
    assert out.tree.counts()["undecided"] == out.floored
    assert 0 < out.undecided_lo.shape[0] <= min(out.floored, search.MAX_LISTED)
    vol = np.prod((out.undecided_hi - out.undecided_lo) / w, axis=1)
    assert np.all(vol <= floor ** region.dim * (1 + 1e-9))
    assert _tiles_root(out.tree, region) == pytest.approx(1.0, rel=1e-12)
    # the undecided volume fraction after each batch never grows, and ends at the floor's boxes
    v = np.array([t[2] for t in out.trace])
    assert np.all(np.diff(v) <= 1e-12)
    lo, hi, _ = out.tree.boxes()
    und = np.prod((hi - lo) / w, axis=1)[out.tree.claims == UNDECIDED].sum()
    assert v[-1] == pytest.approx(und, rel=1e-9)
    assert out.undecided == pytest.approx(und, rel=1e-9)


def test_a_box_budget_leaves_the_open_boxes_undecided_and_says_so(one):
    _, ev, region, kappa, _ = one
    # (the world needs about 300 boxes with the HC4 claim, 2,000 before it)
    out = search.run_search(ev, kappa, max_boxes=100, budget_s=600.0)
    assert out.exhausted and out.stopped == "boxes" and out.floored == 0
    lo, hi, _ = out.tree.boxes()
    w = region.root[1] - region.root[0]
    vols = np.prod((hi - lo) / w, axis=1)
    und = out.tree.claims == UNDECIDED
    assert out.undecided == pytest.approx(vols[und].sum(), rel=1e-9)
    # the listed boxes are the largest undecided ones
    listed = np.prod((out.undecided_hi - out.undecided_lo) / w, axis=1)
    assert listed.min() >= np.sort(vols[und])[::-1][listed.size - 1] * (1 - 1e-12)
    assert _tiles_root(out.tree, region) == pytest.approx(1.0, rel=1e-12)


def test_inconclusive_record_rechecks_its_closed_leaves(one):
    p, ev, region, kappa, delta = one
    r = prove_navigation(p, kappa=kappa, delta=delta, max_boxes=100)
    assert r.verdict == "inconclusive" and r.counts["undecided"] > 0
    assert 0 < r.undecided_volume < r.region_volume
    assert recheck_navigation(r.record, p) == []


@pytest.mark.parametrize("budget", [{"max_boxes": 1}, {"budget_s": 1e-9}])
def test_a_budget_too_small_is_inconclusive_with_the_whole_box(one, budget):
    p, _, _, kappa, delta = one
    r = prove_navigation(p, kappa=kappa, delta=delta, **budget)
    assert r.verdict == "inconclusive" and r.status == "budget"
    assert r.undecided_volume == pytest.approx(r.region_volume, rel=1e-12)
    assert len(r.undecided_boxes) >= 1
    assert set(r.counts) == set(CLAIM_NAMES)
    assert sum(r.counts.values()) == r.counts["undecided"] >= 1
    assert "undecided" in r.message
    assert ("box budget" if "max_boxes" in budget else "time budget") in r.message
    assert int(UNDECIDED) in NavigationTree.from_dict(r.record["tree"]).claims


class _Done:
    def __init__(self, value):
        self.value = value

    def get(self):
        return self.value


class _InProcessPool:
    """multiprocessing's Pool, run in this process (the sharing out without the processes)."""

    def __init__(self, n, initializer, initargs):
        self.jobs = 0
        initializer(*initargs)

    def apply_async(self, fn, args):
        self.jobs += 1
        return _Done(fn(*args))

    def terminate(self):
        _InProcess.jobs += self.jobs

    def join(self):
        pass


class _InProcess:
    jobs = 0
    Pool = _InProcessPool


def test_batches_shared_out_give_the_same_record(one, monkeypatch):
    _, ev, region, kappa, _ = one
    monkeypatch.setattr(search, "BATCH", 64)
    monkeypatch.setattr(search, "MIN_SHARE", 8)
    single = search.run_search(ev, kappa, max_boxes=10**7, budget_s=600.0)
    monkeypatch.setattr(search.mp, "get_context", lambda method: _InProcess)
    shared = search.run_search(ev, kappa, max_boxes=10**7, budget_s=600.0, workers=3)
    assert _InProcess.jobs > 0
    assert not shared.exhausted and shared.boxes == single.boxes
    assert shared.tree.to_dict() == single.tree.to_dict()
    cut = search.run_search(ev, kappa, max_boxes=100, budget_s=600.0, workers=3)
    ref = search.run_search(ev, kappa, max_boxes=100, budget_s=600.0)
    assert cut.exhausted and cut.tree.to_dict() == ref.tree.to_dict()
    assert _tiles_root(cut.tree, region) == pytest.approx(1.0, rel=1e-12)


@pytest.mark.slow
def test_two_workers_give_the_same_record(one, monkeypatch):
    p, ev, region, kappa, delta = one
    monkeypatch.setattr(search, "MIN_SHARE", 8)
    monkeypatch.setattr(search, "BATCH", 64)
    single = search.run_search(ev, kappa, max_boxes=10**7, budget_s=600.0)
    r = prove_navigation(p, kappa=kappa, delta=delta, max_boxes=10**7, budget_s=600.0,
                         workers=2)
    assert r.verdict == "holds" and r.boxes == single.boxes
    assert r.record["tree"] == single.tree.to_dict()
    assert recheck_navigation(r.record, p) == []


def test_an_angular_leaf_is_recorded_with_mask_0_and_re_proves(monkeypatch):
    """Regression (paper-fig3, a 120 s run's record failed its re-check): the angular claim is
    tried on boxes whose shell mask is not 0, and was recorded with that mask, which the re-check
    refuses for this claim; it uses no mask, so the record holds 0 and the leaf re-proves (both
    the claim's closing, cone6, and the recording, frontier6, now give it mask 0). The HC4
    claim, which comes first and would take the box, is off, the angular claim on."""
    monkeypatch.setattr(closing, "HC4", False)
    monkeypatch.setattr(closing, "ANGULAR", True)  # (off by default on paper-fig3)
    ws = load_scenario("paper-fig3")
    region = navigation_region(prepare(ws), delta=ws.certification.delta)
    ev = ClaimEvaluators(region)
    lo = np.array([[16.59591688709858, 0.0, 17.872525878413853, 8.936262939206927, 20.0,
                    -2.0000000000230007]])
    hi = np.array([[17.872525878413853, 2.5532179826305503, 20.425743861044403,
                    10.212871930522201, 21.000000000011504, -1.0000000000115004]])
    kappa = ws.navigation.kappa
    rlo, rhi = region.root
    cl = closing.close_batch(ev, lo, hi, kappa, saddle_width=0.05 * float(np.max(rhi - rlo)))
    assert cl.code[0] == SADDLE_ANGULAR
    leaves = search._Leaves(ev.psi.dim)
    leaves.add(cl.code, cl.constraint, cl.vector, cl.mask, cl.radial)
    _, _, vec, masks, _ = leaves.arrays()
    assert masks.tolist() == [0]
    ch = _Checker(region)
    assert _leaf_ok(ch, lo[0], hi[0], kappa, SADDLE_ANGULAR, (vec[0], masks[0]))
    assert not _leaf_ok(ch, lo[0], hi[0], kappa, SADDLE_ANGULAR, (vec[0], 1))  # a shell mask


def test_forked_workers_give_the_same_record_when_the_box_budget_binds(one, monkeypatch):
    """Two real (forked) processes against one, with a box budget that stops the search: the
    same record (the budget binds at a batch's end, whatever the timing)."""
    p, ev, region, kappa, delta = one
    if search.START != "fork":
        pytest.skip("no fork on this platform")
    monkeypatch.setattr(search, "MIN_SHARE", 4)
    monkeypatch.setattr(search, "BATCH", 16)
    a = search.run_search(ev, kappa, max_boxes=150, budget_s=600.0)
    b = search.run_search(ev, kappa, max_boxes=150, budget_s=600.0, workers=2)
    assert a.stopped == b.stopped == "boxes" and a.boxes == b.boxes
    assert a.tree.to_dict() == b.tree.to_dict()


def test_certify_proves_nf_with_the_default_workers(one, monkeypatch):
    """certify's NF call (prove_for_certificate) gives the one-process record with its default
    NF_WORKERS processes."""
    from canav_verify.navigation import certificate

    p, ev, region, kappa, delta = one
    monkeypatch.setattr(search, "MIN_SHARE", 4)
    monkeypatch.setattr(search, "BATCH", 16)
    kw = {"delta": delta, "epsilon": 1.0, "budget_s": 60.0, "seed": 0, "max_boxes": 700}
    one_proc = certificate.prove_for_certificate(p, workers=1, **kw)
    default = certificate.prove_for_certificate(p, **kw)
    assert certificate.NF_WORKERS == (2 if search.START == "fork" else 1)
    assert default.records == one_proc.records
