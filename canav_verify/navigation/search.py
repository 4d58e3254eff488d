"""The NF branch and bound: breadth first over ``(q, x)``, closed in batches, no box stored.

Each box is closed by a claim (:mod:`.closing`) or bisected at its split point along the side of
largest smear of the field (:func:`.closing.smear_dims`; the side is recorded). Which boxes are
examined first changes neither the claims nor the splits (both depend on the box alone), only
the numbering of the record and what is left open when the budget runs out.

The boxes are examined breadth first, in increasing id: the largest first, so the undecided
volume falls as fast as it can, and the splits come out in the record's breadth-first numbering
(:mod:`.record`: one bit per box). The boxes a batch splits get consecutive split numbers, so
their children are one range of ids: the open boxes are a queue of id ranges, and a batch's
boxes are rebuilt from the split record when it is examined (:func:`.record.rebuild_boxes`).
The memory is thus the record's alone (5 bytes per split; per leaf its claim and its claim's
data, a vector in a byte per component, :func:`.record.record_vectors`), and no box is given up
because too many are open (main gave up the deepest beyond 2^22 open boxes, 12 M of them on a
15-minute paper-fig3 run). A box is left UNDECIDED only

* at the width floor: open at depth ``dim * log2(1 / floor)`` (its volume ``floor^dim`` of the
  root's, as if every side were ``floor`` times the root's), so that a region no claim closes
  (e.g. J's collinear critical family) does not take the whole budget; ``floor = 0`` never
  gives up;
* when the budget stops the search (``max_boxes`` boxes examined, ``budget_s`` seconds, or the
  record's int32 box ids): the boxes still open (``SearchOutcome.stopped`` says which budget).
"""

from __future__ import annotations

import multiprocessing as mp
import time
from collections import deque
from dataclasses import dataclass

import numpy as np

from canav_verify.navigation.closing import OPEN, close_batch, smear_dims
from canav_verify.navigation.evaluators import ClaimEvaluators
from canav_verify.navigation.nf_region import navigation_region
from canav_verify.navigation.record import (
    MASKLESS,
    NO_CRITICAL,
    OUTSIDE,
    RADIAL,
    SADDLES,
    UNDECIDED,
    NavigationTree,
    rebuild_boxes,
    split_point,
)
from canav_verify.navigation.relative import is_relative
from canav_verify.navigation.relative_evaluators import RelativeEvaluators

__all__ = ["FLOOR", "SearchOutcome", "run_search"]

BATCH = 16384
# default width floor (fraction of the root's sides, as a volume): on paper-fig3 the claims
# close J's collinear family at half-widths of 0.01-0.08 m, 2^-12 to 2^-9 of the root's 81.7 m
# robot sides, so 2^-14 gives up only well below that (never reached in a 4-minute run)
FLOOR = 2.0 ** -14
ID_LIMIT = 2**31 - 1  # the record's box ids are int32: the search stops before them
MIN_SHARE = 1024  # smallest batch share worth sending to another process
# chunks per worker process of a batch (round 8: with an even split, 2 processes on a 2-core
# machine that 3 other jobs load took 45 s for what 1 process did in 30 s, the batch waiting on
# the slower share)
CHUNKS = 4
MAX_LISTED = 20  # undecided boxes kept with their corners (the largest)
# worker processes: forked where the platform can (no re-import of the caller's main module, so
# no ``__main__`` guard is needed, and the workers inherit the compiled evaluators), else spawned
START = "fork" if "fork" in mp.get_all_start_methods() else "spawn"


@dataclass(frozen=True)
class SearchOutcome:
    """The tree, the number of boxes examined, whether some box is undecided, and why.

    Attributes
    ----------
    tree : NavigationTree
    boxes : int
        Boxes examined.
    exhausted : bool
        Some box is UNDECIDED (width floor or budget).
    undecided_lo, undecided_hi : ndarray (n, dim)
        Up to :data:`MAX_LISTED` of the largest UNDECIDED boxes.
    floored : int
        Boxes given up at the width floor.
    trace : tuple of (int, float, float)
        ``(boxes examined, seconds, undecided volume fraction)`` after every batch (the
        fraction counts open and given-up boxes, relative to the root box).
    undecided : float
        Volume fraction (of the root box) of the UNDECIDED leaves.
    stopped : str
        What stopped the search before every box was examined: ``"boxes"``, ``"seconds"`` or
        ``"ids"`` (the int32 box ids); ``""`` when every box was examined.
    """

    tree: NavigationTree
    boxes: int
    exhausted: bool
    undecided_lo: np.ndarray
    undecided_hi: np.ndarray
    floored: int = 0
    trace: tuple = ()
    undecided: float = 0.0
    stopped: str = ""


class _Array:
    """A growable 1-D array (capacity doubled when full)."""

    def __init__(self, dtype):
        self.a = np.empty(1 << 12, dtype=dtype)
        self.n = 0

    def extend(self, v) -> None:
        m = self.n + v.size
        if m > self.a.size:
            grown = np.empty(max(m, 2 * self.a.size), dtype=self.a.dtype)
            grown[:self.n] = self.a[:self.n]
            self.a = grown
        self.a[self.n:m] = v
        self.n = m

    def view(self) -> np.ndarray:
        return self.a[:self.n]


class _Leaves:
    """The leaves in increasing id (the order of the search): claim, plus its own data only."""

    def __init__(self, q: int):
        self.q = q
        self.codes, self.con, self.vec, self.mask, self.rad = [], [], [], [], []

    def add(self, codes, con=None, vec=None, mask=None, rad=None) -> None:
        if codes.size == 0:
            return
        self.codes.append(codes.astype(np.uint8, copy=False))
        if con is None:
            return
        has_vec = _has_vec(codes)
        v = vec[has_vec]
        with np.errstate(invalid="ignore"):
            small = v.astype(np.int8)
        # integer vectors (record_vectors) are kept in a byte per component
        self.vec.append(small if np.array_equal(small, v) else v)
        self.con.append(con[codes == OUTSIDE].astype(np.uint8))
        # a claim that uses no shell mask is recorded with mask 0 (the angular claim is tried
        # on boxes of any mask, and the re-check refuses it with another)
        mask = np.where(np.isin(codes, MASKLESS), 0, mask)
        self.mask.append(mask[has_vec | (codes == RADIAL)].astype(np.uint32))
        self.rad.append(rad[codes == RADIAL].astype(np.int8))

    def arrays(self):
        """``(codes, constraint, vectors, masks, radial)``, each list freed once joined."""
        out = []
        for name, shape, dt in (("codes", (0,), np.uint8), ("con", (0,), np.uint8),
                                ("vec", (0, self.q), np.float64), ("mask", (0,), np.uint32),
                                ("rad", (0,), np.int8)):
            lst = getattr(self, name)
            out.append(np.concatenate(lst).astype(dt, copy=False) if lst
                       else np.zeros(shape, dtype=dt))
            setattr(self, name, [])
            del lst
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


def _init_worker(prepared, delta, near=0.0, relative=False) -> None:
    # the evaluators of the tree being grown: FAR's with its NEAR box, or NEAR's (relative.py)
    cls = RelativeEvaluators if relative else ClaimEvaluators
    _WORKER["ev"] = cls(navigation_region(prepared, delta=delta))
    _WORKER["ev"].near = near


def _init_forked(ev) -> None:
    _WORKER["ev"] = ev  # a forked worker inherits this process's compiled evaluators


def _examine_in_worker(args) -> tuple:
    return _examine(_WORKER["ev"], *args)


class _Growth:
    """The branch and bound's state: open id ranges, splits and leaves (root id 0)."""

    def __init__(self, ev, kappa, floor: float, root, pool=None, workers: int = 1):
        self.ev, self.kappa = ev, kappa
        # ``pool``: a pool, or a callable that makes one when a batch first needs it (a run
        # whose batches are all small starts no process)
        self.rlo, self.rhi = (np.asarray(r, dtype=np.float64) for r in root)
        self.root_w = self.rhi - self.rlo
        self.pool, self.workers = pool, workers
        self.saddle_width = 0.05 * float(np.max(self.root_w))
        dim = ev.region.dim
        self.max_depth = int(np.ceil(dim * np.log2(1.0 / floor))) if floor > 0 else np.inf
        # open boxes: [first id, end id, depth, volume fraction], in increasing id
        self.queue = deque([[0, 1, 0, 1.0]])
        self.n_open, self.open_vol = 1, 1.0
        self.parents, self.dims = _Array(np.int32), _Array(np.uint8)
        self.leaves = _Leaves(ev.psi.dim)
        self.listed_lo, self.listed_hi = [], []  # floored boxes kept with their corners
        self.given_up = 0.0
        self.floored = self.boxes = 0
        self.trace = []
        self.stopped = ""

    def _boxes(self, ids):
        return rebuild_boxes(self.rlo, self.rhi, self.parents.view(), self.dims.view(), ids)

    def _pop(self, n: int):
        """Up to ``n`` open boxes of the first range (one depth): ``(depth, ids, lo, hi)``."""
        first = self.queue[0]
        a, b, depth, vol = first
        m = min(b - a, n)
        ids = np.arange(a, a + m, dtype=np.int64)
        lo, hi = self._boxes(ids)
        if m == b - a:
            self.queue.popleft()
        else:
            vol = float(_volumes(lo, hi, self.root_w).sum())
            first[0], first[3] = a + m, first[3] - vol
        self.n_open -= m
        self.open_vol -= vol
        return depth, ids, lo, hi

    def _examine(self, lo, hi) -> tuple:
        """:func:`_examine`, its rows shared out to the pool in CHUNKS chunks per process
        (taken as processes come free, so a process that gets less of a busy machine's time
        takes fewer; this one waits), joined in row order; each box's result depends on the
        box alone, so the record does not depend on the number of workers."""
        args = (self.kappa, self.saddle_width)
        n = lo.shape[0]
        if self.pool is None or n < MIN_SHARE * self.workers:
            return _examine(self.ev, *args, lo, hi)
        if callable(self.pool) and not hasattr(self.pool, "apply_async"):
            self.pool = self.pool()
        m = max(1, min(CHUNKS * self.workers, n // MIN_SHARE))
        cuts = np.linspace(0, n, m + 1).astype(int)
        jobs = [self.pool.apply_async(_examine_in_worker, ((*args, lo[a:b], hi[a:b]),))
                for a, b in zip(cuts[:-1], cuts[1:], strict=True)]
        parts = [job.get() for job in jobs]
        return tuple(np.concatenate([p[k] for p in parts]) for k in range(6))

    def grow(self, max_boxes: int, deadline: float, t0: float, progress=None) -> None:
        """Examine batches until no box is open or a budget is spent."""
        while self.queue:
            if self.boxes >= max_boxes:
                self.stopped = "boxes"
            elif time.perf_counter() > deadline:
                self.stopped = "seconds"
            elif 2 * (self.parents.n + BATCH) + 2 > ID_LIMIT:
                self.stopped = "ids"
            if self.stopped:
                break
            depth, ids, lo, hi = self._pop(BATCH)
            self.boxes += ids.size
            code, con, vec, mask, rad, j = self._examine(lo, hi)
            op = code == OPEN
            if depth >= self.max_depth and op.any():  # the width floor: give up
                code = code.copy()
                code[op] = UNDECIDED
                self.floored += int(op.sum())
                self.given_up += float(_volumes(lo[op], hi[op], self.root_w).sum())
                self._list(lo[op], hi[op])
                op[:] = False
            leaf = ~op
            self.leaves.add(code[leaf], con[leaf], vec[leaf], mask[leaf], rad[leaf])
            if op.any():
                k0 = self.parents.n
                self.parents.extend(ids[op].astype(np.int32))
                self.dims.extend(j.astype(np.uint8))
                # the children 2k+1, 2k+2 of the new splits k0 .. k1 - 1: one range of ids
                plo, phi = lo[op], hi[op]
                r = np.arange(plo.shape[0])
                mid = split_point(plo[r, j], phi[r, j])
                ahi, blo = phi.copy(), plo.copy()
                ahi[r, j] = mid
                blo[r, j] = mid
                vol = float(_volumes(plo, ahi, self.root_w).sum()
                            + _volumes(blo, phi, self.root_w).sum())
                self.queue.append([2 * k0 + 1, 2 * self.parents.n + 1, depth + 1, vol])
                self.n_open += 2 * r.size
                self.open_vol += vol
            self.trace.append((self.boxes, time.perf_counter() - t0,
                               self.open_vol + self.given_up))
            if progress is not None:
                progress(self.boxes, self.n_open)

    def _list(self, lo, hi) -> None:
        room = MAX_LISTED - sum(a.shape[0] for a in self.listed_lo)
        if room > 0:
            self.listed_lo.append(lo[:room])
            self.listed_hi.append(hi[:room])

    def close_out(self) -> None:
        """The boxes still open become UNDECIDED leaves (the first, the largest, listed)."""
        if not self.queue:
            return
        first = np.arange(self.queue[0][0], min(self.queue[0][1],
                                                self.queue[0][0] + MAX_LISTED))
        lo, hi = self._boxes(first)
        self.listed_lo.insert(0, lo)
        self.listed_hi.insert(0, hi)
        self.leaves.add(np.full(self.n_open, UNDECIDED, dtype=np.uint8))
        self.given_up += self.open_vol
        self.queue.clear()
        self.n_open, self.open_vol = 0, 0.0

    def outcome(self, region) -> SearchOutcome:
        codes, con, vec, msk, rad = self.leaves.arrays()
        self.leaves = None
        tree = NavigationTree(
            dim=region.dim, root_lo=self.rlo, root_hi=self.rhi,
            split_parent=self.parents.view(), split_dim=self.dims.view(), claims=codes,
            constraint=con, vectors=vec, masks=msk, radial=rad)
        d = region.dim
        lo = np.concatenate(self.listed_lo)[:MAX_LISTED] if self.listed_lo else np.zeros((0, d))
        hi = np.concatenate(self.listed_hi)[:MAX_LISTED] if self.listed_hi else np.zeros((0, d))
        exhausted = bool(self.stopped) or self.floored > 0
        return SearchOutcome(tree, self.boxes, exhausted, lo, hi, self.floored,
                             tuple(self.trace), self.given_up if exhausted else 0.0,
                             self.stopped)


def run_search(ev, kappa, *, max_boxes: int, budget_s: float, progress=None,
               floor: float = FLOOR, workers: int = 1, root=None) -> SearchOutcome:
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
        Processes examining each batch (``workers`` others while this one waits, started when
        a batch first has MIN_SHARE boxes per process: forked, see START); the record is the
        same for any number. Where processes are spawned (no fork), a script that asks for
        more than one needs the ``if __name__ == "__main__":`` guard (spawned processes import
        the main module).
    root : (ndarray, ndarray), optional
        The root box (default: the region's; NEAR's root over (a, x) for relative evaluators,
        :mod:`.relative`).
    """
    region = ev.region
    t0 = time.perf_counter()

    def start():
        ctx = mp.get_context(START)
        if START == "fork":
            return ctx.Pool(workers, _init_forked, (ev,))
        return ctx.Pool(workers, _init_worker, (region.prepared, region.delta,
                                                float(getattr(ev, "near", 0.0)), is_relative(ev)))

    g = _Growth(ev, kappa, floor, region.root if root is None else root,
                start if workers > 1 else None, workers)
    try:
        g.grow(max_boxes, t0 + budget_s, t0, progress)
    finally:
        if g.pool is not None and hasattr(g.pool, "apply_async"):
            g.pool.terminate()
            g.pool.join()
    g.close_out()
    return g.outcome(region)
