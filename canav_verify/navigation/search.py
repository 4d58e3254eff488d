"""The NF branch and bound: a bounded frontier of boxes over ``(q, x)``, closed in batches.

Each box is closed by a claim (:mod:`.closing`) or bisected at its split point along the side of
largest smear of the field (:func:`.closing.smear_dims`; the side is recorded). Which boxes are
examined first changes neither the claims nor the splits (both depend on the box alone), only
the numbering of the record and what is left open when the budget runs out:

* the open boxes are kept by depth and the shallowest (largest) come first, so the undecided
  volume falls as fast as it can (breadth first); beyond :data:`MAX_OPEN` open boxes the
  deepest are given up (UNDECIDED leaves), which bounds the memory. Above :data:`WIDE_OPEN`
  (by default the cap itself) the deepest come first instead (depth first: the frontier then
  grows by at most ``2 * BATCH`` boxes per level, so a deep finite tree completes in bounded
  memory, but a region no claim closes takes all the budget: on a two-robot world depth
  first above 65,536 open boxes left 1.35% of the root undecided after 1.4 M boxes, breadth
  first 0.02% after 1.5 M);
* a box still open at depth ``dim * log2(1 / floor)`` (its volume ``floor^dim`` of the root's,
  as if every side were ``floor`` times the root's) is given up instead of split, so a region
  no claim closes (e.g. J's collinear critical family) does not take the whole budget;
  ``floor = 0`` never gives up.

The run ends when no box is left, or when ``max_boxes`` boxes were examined or ``budget_s``
seconds passed: the boxes still open are then UNDECIDED leaves. The record is stored as it
grows in compact arrays (5 bytes per split; per leaf its id, its claim and only the data its
claim needs), which dominate the memory of a long run.
"""

from __future__ import annotations

import multiprocessing as mp
import time
from dataclasses import dataclass

import numpy as np

from canav_verify.navigation.closing import OPEN, close_batch, smear_dims
from canav_verify.navigation.evaluators import ClaimEvaluators
from canav_verify.navigation.nf_region import navigation_region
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
MAX_OPEN = 1 << 22  # cap of the frontier (about 0.45 GB for two robots, 0.6 GB for three)
WIDE_OPEN = MAX_OPEN  # above this many open boxes the deepest are examined first
# default width floor (fraction of the root's sides, as a volume): on paper-fig3 the claims
# close J's collinear family at half-widths of 0.01-0.08 m, 2^-12 to 2^-9 of the root's 81.7 m
# robot sides, so 2^-14 gives up only well below that (never reached in a 4-minute run)
FLOOR = 2.0 ** -14
ID_LIMIT = 2**31 - 1  # the record's box ids are int32: the search stops before them
MIN_SHARE = 1024  # smallest batch share worth sending to another process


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
        """Every open chunk ``(depth, lo, hi, ids, volume)``, shallowest first (deterministic)."""
        out = [(d, *c) for d in sorted(self.buckets) for c in self.buckets[d]]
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
        self.ids = []  # each list is freed once concatenated (the peak of a long run)
        codes = np.concatenate(self.codes)
        self.codes = []
        order = np.argsort(ids, kind="stable")
        del ids
        out = [codes[order]]
        for sel, name, shape, dt in (
                (codes == OUTSIDE, "con", (0,), np.uint8),
                (_has_vec(codes), "vec", (0, self.q), np.float64),
                (_has_vec(codes) | (codes == RADIAL), "mask", (0,), np.uint32),
                (codes == RADIAL, "rad", (0,), np.int8)):
            lst = getattr(self, name)
            sub = np.concatenate(lst) if lst else np.zeros(shape, dtype=dt)
            setattr(self, name, [])
            del lst
            rank = np.cumsum(sel) - 1
            out.append(sub[rank[order[sel[order]]]])
            del sub, rank
        return tuple(out)


def _has_vec(codes) -> np.ndarray:
    return (codes == NO_CRITICAL) | np.isin(codes, SADDLES)


def _volumes(lo, hi, root_w) -> np.ndarray:
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.where(root_w > 0, (hi - lo) / np.where(root_w > 0, root_w, 1.0), 1.0)
    return np.prod(r, axis=1)


def _examine(ev, kappa, saddle_width, lo, hi) -> tuple:
    """Claims of a batch and, for its open boxes, the side to bisect (in row order)."""
    cl = close_batch(ev, lo, hi, kappa, saddle_width=saddle_width)
    op = cl.code == OPEN
    j = smear_dims(ev, lo[op], hi[op], kappa) if op.any() else np.zeros(0, dtype=np.int64)
    return cl.code, cl.constraint, cl.vector, cl.mask, cl.radial, j


_WORKER: dict = {}


def _init_worker(prepared, delta) -> None:
    _WORKER["ev"] = ClaimEvaluators(navigation_region(prepared, delta=delta))


def _examine_in_worker(args) -> tuple:
    return _examine(_WORKER["ev"], *args)


class _Growth:
    """The branch and bound's state: frontier, splits and leaves (numbered from the root, 0)."""

    def __init__(self, ev, kappa, floor: float, root_w, pool=None, workers: int = 1):
        self.ev, self.kappa, self.root_w = ev, kappa, root_w
        self.pool, self.workers = pool, workers
        self.saddle_width = 0.05 * float(np.max(root_w))
        dim = ev.region.dim
        self.max_depth = int(np.ceil(dim * np.log2(1.0 / floor))) if floor > 0 else np.inf
        self.front = _Frontier(root_w)
        self.parents, self.dims = [], []
        self.n_splits = 0
        self.leaves = _Leaves(ev.psi.dim)
        self.und_lo, self.und_hi = [], []
        self.given_up = 0.0
        self.floored = self.boxes = 0
        self.trace = []
        self.exhausted = False

    def _give_up(self, lo, hi, ids) -> None:
        self.leaves.add(ids, np.full(ids.size, UNDECIDED, dtype=np.uint8))
        self.und_lo.append(lo)
        self.und_hi.append(hi)
        self.given_up += float(_volumes(lo, hi, self.root_w).sum())
        self.exhausted = True

    def _examine(self, lo, hi) -> tuple:
        """:func:`_examine`, its rows shared out to the pool (this process takes the first
        share); each box's result depends on the box alone, so the record does not depend on
        the number of workers."""
        args = (self.kappa, self.saddle_width)
        n = lo.shape[0]
        if self.pool is None or n < MIN_SHARE * self.workers:
            return _examine(self.ev, *args, lo, hi)
        cuts = np.linspace(0, n, self.workers + 1).astype(int)
        jobs = [self.pool.apply_async(_examine_in_worker, ((*args, lo[a:b], hi[a:b]),))
                for a, b in zip(cuts[1:-1], cuts[2:], strict=True)]
        parts = [_examine(self.ev, *args, lo[:cuts[1]], hi[:cuts[1]])]
        parts += [job.get() for job in jobs]
        return tuple(np.concatenate([p[k] for p in parts]) for k in range(6))

    def grow(self, max_boxes: int, deadline: float, t0: float, progress=None) -> None:
        """Examine batches until the frontier is empty or a budget is spent."""
        front = self.front
        while front.size:
            if (self.boxes >= max_boxes or time.perf_counter() > deadline
                    or 2 * (self.n_splits + BATCH) + 2 > ID_LIMIT):
                self.exhausted = True
                break
            depth, lo, hi, ids = front.pop(BATCH, deepest=front.size > WIDE_OPEN)
            self.boxes += lo.shape[0]
            code, con, vec, mask, rad, j = self._examine(lo, hi)
            done = code != OPEN
            self.leaves.add(ids[done], code[done], con[done], vec[done], mask[done], rad[done])
            op = ~done
            if depth >= self.max_depth and op.any():
                self.floored += int(op.sum())
                self._give_up(lo[op], hi[op], ids[op])
            elif op.any():
                plo, phi, pid = lo[op], hi[op], ids[op]
                k = self.n_splits + np.arange(pid.size, dtype=np.int64)
                self.n_splits += pid.size
                self.parents.append(pid.astype(np.int32))
                self.dims.append(j.astype(np.uint8))
                r = np.arange(pid.size)
                mid = split_point(plo[r, j], phi[r, j])
                ahi, blo = phi.copy(), plo.copy()
                ahi[r, j] = mid
                blo[r, j] = mid
                clo, chi = np.concatenate([plo, blo]), np.concatenate([ahi, phi])
                front.push(depth + 1, clo, chi, np.concatenate([2 * k + 1, 2 * k + 2]),
                           float(_volumes(clo, chi, self.root_w).sum()))
            while front.size > MAX_OPEN:  # the cap: give up the deepest boxes
                self._give_up(*front.pop(front.size - MAX_OPEN, deepest=True)[1:])
            self.trace.append((self.boxes, time.perf_counter() - t0,
                               front.volume + self.given_up))
            if progress is not None:
                progress(self.boxes, front.size)

    def close_out(self) -> None:
        """The boxes still open become UNDECIDED leaves."""
        for _, lo, hi, ids, _ in self.front.drain():
            self._give_up(lo, hi, ids)

    def outcome(self, region) -> SearchOutcome:
        codes, con, vec, msk, rad = self.leaves.sorted()
        self.leaves = None
        rlo, rhi = region.root
        p = np.concatenate(self.parents) if self.parents else np.zeros(0, np.int32)
        tree = NavigationTree(
            dim=region.dim, root_lo=rlo, root_hi=rhi, split_parent=p,
            split_dim=np.concatenate(self.dims) if self.dims else np.zeros(0, np.uint8),
            claims=codes, constraint=con, vectors=vec, masks=msk, radial=rad)
        d = region.dim
        return SearchOutcome(tree, self.boxes, self.exhausted,
                             np.concatenate(self.und_lo) if self.und_lo else np.zeros((0, d)),
                             np.concatenate(self.und_hi) if self.und_hi else np.zeros((0, d)),
                             self.floored, tuple(self.trace))


def run_search(ev, kappa, *, max_boxes: int, budget_s: float, progress=None,
               floor: float = FLOOR, workers: int = 1) -> SearchOutcome:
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
    workers : int
        Processes examining each batch (this one and ``workers - 1`` spawned ones, each with
        its own evaluators); the record is the same for any number. A script that asks for
        more than one needs the ``if __name__ == "__main__":`` guard (spawned processes import
        the main module).
    """
    region = ev.region
    rlo, rhi = region.root
    t0 = time.perf_counter()
    pool = None
    if workers > 1:
        pool = mp.get_context("spawn").Pool(workers - 1, _init_worker,
                                            (region.prepared, region.delta))
    try:
        g = _Growth(ev, kappa, floor, rhi - rlo, pool, workers)
        g.front.push(0, rlo[None, :].copy(), rhi[None, :].copy(), np.zeros(1, dtype=np.int64),
                     1.0)
        g.grow(max_boxes, t0 + budget_s, t0, progress)
    finally:
        if pool is not None:
            pool.terminate()
            pool.join()
    g.close_out()
    return g.outcome(region)
