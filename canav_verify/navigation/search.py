"""The NF branch and bound: a bounded frontier of boxes over ``(q, x)``, closed in batches.

Each box is closed by a claim (:mod:`.closing`) or bisected at its split point along the side of
largest smear of the field (:func:`.closing.smear_dims`; the side is recorded). Which boxes are
examined first changes neither the claims nor the splits (both depend on the box alone), only
the numbering of the record and what is left open when the budget runs out:

* the open boxes are kept by depth; while fewer than :data:`WIDE_OPEN` are open the shallowest
  (largest) come first, so the undecided volume falls as fast as it can; above that the deepest
  come first (depth first), so the frontier grows by at most ``2 * BATCH`` boxes per level;
* a box still open at depth ``dim * log2(1 / floor)`` (its volume ``floor^dim`` of the root's,
  as if every side were ``floor`` times the root's) is given up (an UNDECIDED leaf) instead of
  split, so a region no claim closes (e.g. J's collinear critical family) does not take the
  whole budget; ``floor = 0`` never gives up;
* beyond :data:`MAX_OPEN` open boxes the deepest are given up too (a safety cap).

The run ends when no box is left, or when ``max_boxes`` boxes were examined or ``budget_s``
seconds passed: the boxes still open are then UNDECIDED leaves. The record is stored as it
grows in compact arrays (5 bytes per split; per leaf its id, its claim and only the data its
claim needs), which dominate the memory of a long run.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from canav_verify.navigation.closing import OPEN, close_batch, smear_dims
from canav_verify.navigation.record import (
    NO_CRITICAL,
    OUTSIDE,
    RADIAL,
    SADDLES,
    UNDECIDED,
    NavigationTree,
    split_point,
)

__all__ = ["FLOOR", "SearchOutcome", "run_search"]

BATCH = 16384
WIDE_OPEN = 1 << 19  # below this many open boxes the shallowest are examined first
MAX_OPEN = 1 << 22  # hard cap of the frontier (about 0.5 GB for three robots)
# default width floor (fraction of the root's sides): on paper-fig3 the claims close J's
# collinear family at half-widths of 0.01-0.08 m, about 2^-11 of the root's 40 m
FLOOR = 2.0 ** -14


@dataclass(frozen=True)
class SearchOutcome:
    """The tree, the number of boxes examined, whether it ran out of budget, the open boxes.

    Attributes
    ----------
    tree : NavigationTree
    boxes : int
        Boxes examined.
    exhausted : bool
        Some box is UNDECIDED (budget, width floor or frontier cap).
    undecided_lo, undecided_hi : ndarray (n, dim)
        The UNDECIDED boxes.
    floored : int
        Boxes given up at the width floor.
    trace : tuple of (int, float, float)
        ``(boxes examined, seconds, undecided volume fraction)`` after every batch (the
        fraction counts open and given-up boxes, relative to the root box).
    """

    tree: NavigationTree
    boxes: int
    exhausted: bool
    undecided_lo: np.ndarray
    undecided_hi: np.ndarray
    floored: int = 0
    trace: tuple = ()


class _Frontier:
    """Open boxes bucketed by depth; chunks of ``(lo, hi, ids)`` arrays, last in first out."""

    def __init__(self, root_w):
        self.root_w = root_w
        self.buckets: dict[int, list] = {}
        self.size = 0
        self.volume = 0.0  # fraction of the root box

    def push(self, depth: int, lo, hi, ids, vol: float) -> None:
        if ids.size:
            self.buckets.setdefault(depth, []).append((lo, hi, ids, vol))
            self.size += ids.size
            self.volume += vol

    def pop(self, n: int, deepest: bool):
        """Up to ``n`` boxes of one depth (the smallest depth, or the largest)."""
        d = max(self.buckets) if deepest else min(self.buckets)
        chunks = self.buckets[d]
        parts, size = [], 0
        while chunks and size < n:
            lo, hi, ids, vol = chunks.pop()
            if size + ids.size > n:
                k = n - size
                part = float(_volumes(lo[:k], hi[:k], self.root_w).sum())
                chunks.append((lo[k:], hi[k:], ids[k:], vol - part))
                lo, hi, ids, vol = lo[:k].copy(), hi[:k].copy(), ids[:k].copy(), part
            parts.append((lo, hi, ids, vol))
            size += ids.size
        if not chunks:
            del self.buckets[d]
        self.size -= size
        vol = sum(p[3] for p in parts)
        self.volume -= vol
        lo, hi, ids = (np.concatenate([p[k] for p in parts]) for k in range(3))
        return d, lo, hi, ids

    def drain(self):
        """Every open box, shallowest first (deterministic order)."""
        out = [c for d in sorted(self.buckets) for c in self.buckets[d]]
        self.buckets, self.size, self.volume = {}, 0, 0.0
        return out


class _Leaves:
    """The leaves in order of creation: id and claim, plus each claim's own data only."""

    def __init__(self, q: int):
        self.q = q
        self.ids, self.codes, self.con, self.vec, self.mask, self.rad = [], [], [], [], [], []

    def add(self, ids, codes, con=None, vec=None, mask=None, rad=None) -> None:
        n = ids.size
        if n == 0:
            return
        self.ids.append(ids.astype(np.int64, copy=False))
        self.codes.append(codes.astype(np.uint8, copy=False))
        has_vec = _has_vec(codes)
        has_mask = has_vec | (codes == RADIAL)
        if con is not None:
            self.con.append(con[codes == OUTSIDE].astype(np.uint8))
            self.vec.append(vec[has_vec])
            self.mask.append(mask[has_mask].astype(np.uint32))
            self.rad.append(rad[codes == RADIAL].astype(np.int8))

    def nbytes(self) -> int:
        return sum(a.nbytes for lst in (self.ids, self.codes, self.con, self.vec, self.mask,
                                         self.rad) for a in lst)

    def sorted(self):
        """``(codes, constraint, vectors, masks, radial)`` in increasing leaf id."""
        ids = np.concatenate(self.ids)
        codes = np.concatenate(self.codes)
        order = np.argsort(ids, kind="stable")
        del ids
        out = [codes[order]]
        for sel, lst, shape, dt in (
                (codes == OUTSIDE, self.con, (0,), np.uint8),
                (_has_vec(codes), self.vec, (0, self.q), np.float64),
                (_has_vec(codes) | (codes == RADIAL), self.mask, (0,), np.uint32),
                (codes == RADIAL, self.rad, (0,), np.int8)):
            sub = np.concatenate(lst) if lst else np.zeros(shape, dtype=dt)
            rank = np.cumsum(sel) - 1
            out.append(sub[rank[order[sel[order]]]])
        return tuple(out)


def _has_vec(codes) -> np.ndarray:
    return (codes == NO_CRITICAL) | np.isin(codes, SADDLES)


def _volumes(lo, hi, root_w) -> np.ndarray:
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.where(root_w > 0, (hi - lo) / np.where(root_w > 0, root_w, 1.0), 1.0)
    return np.prod(r, axis=1)


def run_search(ev, kappa, *, max_boxes: int, budget_s: float, progress=None,
               floor: float = FLOOR) -> SearchOutcome:
    """Run the branch and bound (see the module docstring).

    Parameters
    ----------
    ev : ClaimEvaluators
    kappa : float
    max_boxes : int
        Boxes that may be examined.
    budget_s : float
        Seconds.
    progress : callable, optional
        ``progress(boxes_done, boxes_open)`` after each batch.
    floor : float
        Width floor, a fraction of the root's sides (0: never give up a box); in 0 <= floor < 1.
    """
    region = ev.region
    rlo, rhi = region.root
    root_w = rhi - rlo
    q = ev.psi.dim
    saddle_width = 0.05 * float(np.max(root_w))
    max_depth = int(np.ceil(region.dim * np.log2(1.0 / floor))) if floor > 0 else np.inf
    front = _Frontier(root_w)
    front.push(0, rlo[None, :].copy(), rhi[None, :].copy(), np.zeros(1, dtype=np.int64), 1.0)
    parents, dims = [], []
    n_splits = 0
    leaves = _Leaves(q)
    und_lo, und_hi = [], []
    given_up_vol = 0.0
    floored = 0
    boxes = 0
    trace = []
    t0 = time.perf_counter()
    exhausted = False
    while front.size:
        if boxes >= max_boxes or time.perf_counter() - t0 > budget_s:
            exhausted = True
            break
        depth, lo, hi, ids = front.pop(BATCH, deepest=front.size > WIDE_OPEN)
        boxes += lo.shape[0]
        cl = close_batch(ev, lo, hi, kappa, saddle_width=saddle_width)
        done = cl.code != OPEN
        leaves.add(ids[done], cl.code[done], cl.constraint[done], cl.vector[done],
                   cl.mask[done], cl.radial[done])
        op = ~done
        if depth >= max_depth:
            small = op
            if small.any():
                floored += int(small.sum())
                leaves.add(ids[small], np.full(int(small.sum()), UNDECIDED, dtype=np.uint8))
                und_lo.append(lo[small])
                und_hi.append(hi[small])
                given_up_vol += float(_volumes(lo[small], hi[small], root_w).sum())
                op &= ~small
        if op.any():
            plo, phi, pid = lo[op], hi[op], ids[op]
            j = smear_dims(ev, plo, phi, kappa)
            k = n_splits + np.arange(pid.size, dtype=np.int64)
            n_splits += pid.size
            parents.append(pid.astype(np.int32))
            dims.append(j.astype(np.uint8))
            r = np.arange(pid.size)
            mid = split_point(plo[r, j], phi[r, j])
            alo, ahi = plo, phi.copy()
            ahi[r, j] = mid
            blo, bhi = plo.copy(), phi
            blo[r, j] = mid
            clo, chi = np.concatenate([alo, blo]), np.concatenate([ahi, bhi])
            front.push(depth + 1, clo, chi, np.concatenate([2 * k + 1, 2 * k + 2]),
                       float(_volumes(clo, chi, root_w).sum()))
        while front.size > MAX_OPEN:  # the cap: give up the deepest boxes
            _, slo, shi, sid = front.pop(front.size - MAX_OPEN, deepest=True)
            leaves.add(sid, np.full(sid.size, UNDECIDED, dtype=np.uint8))
            und_lo.append(slo)
            und_hi.append(shi)
            given_up_vol += float(_volumes(slo, shi, root_w).sum())
        trace.append((boxes, time.perf_counter() - t0, front.volume + given_up_vol))
        if progress is not None:
            progress(boxes, front.size)
    for lo, hi, ids, _ in front.drain():
        leaves.add(ids, np.full(ids.size, UNDECIDED, dtype=np.uint8))
        und_lo.append(lo)
        und_hi.append(hi)
    exhausted = exhausted or bool(und_lo)
    codes, con, vec, msk, rad = leaves.sorted()
    del leaves
    tree = NavigationTree(
        dim=region.dim, root_lo=rlo, root_hi=rhi,
        split_parent=np.concatenate(parents) if parents else np.zeros(0, np.int32),
        split_dim=np.concatenate(dims) if dims else np.zeros(0, np.uint8),
        claims=codes, constraint=con, vectors=vec, masks=msk, radial=rad)
    d = region.dim
    return SearchOutcome(tree, boxes, exhausted,
                         np.concatenate(und_lo) if und_lo else np.zeros((0, d)),
                         np.concatenate(und_hi) if und_hi else np.zeros((0, d)),
                         floored, tuple(trace))
