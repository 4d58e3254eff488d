"""Interval branch and bound for ``sup f`` / ``inf f`` over a :class:`Region` (DESIGN 3.2, 4).

The engine maximises ``g = f`` (sup) or ``g = -f`` (inf; negation is exact in intervals):

1. a seeded witness search (:mod:`.witness`) gives a first incumbent: a feasible point and the
   outward-rounded lower end of ``g`` there;
2. best first on the interval upper bound of ``g``, in batches: pop the ``k`` best open boxes,
   bisect each along its widest side (widths scaled by the root box's widths, or in absolute
   units with ``split="absolute"``) at :func:`~canav_verify.bounds.proof.split_point`, and
   enclose ``g`` and the constraint on all children at once (vectorized float64 intervals);
3. children the constraint proves outside are dropped (leaf claim ``OUTSIDE``); children whose
   bound cannot beat the incumbent are dropped (leaf claim ``BOUNDED``: their bound is below the
   incumbent, hence below the final sound side); midpoints of the best children that are
   certainly feasible are witness candidates, and a new incumbent is polished locally now and
   then; with contraction (``contract=True``) the best candidates and the incumbent are also
   improved by a vectorized compass search (:mod:`.compass`), and ``cut_gap`` may raise the
   objective cut and the pruning level above the incumbent by a share of the gap (the sound
   side is then kept at least that level);
4. stop at the relative gap ``U - L <= gap * max(|L|, |U|, tiny)`` (or ``U - L <= atol``), the
   time budget, the box budget, or a full open list (bounded memory: status ``"budget"``).

``f`` may be given as several equivalent forms (e.g. a norm expanded with unit-vector dot
products, and the same norm from its components): every form is enclosed and the enclosures are
intersected, which fights the dependency effect where one form is poor.

The sound side is the maximum of the interval bounds over every leaf not proved outside (open,
pruned or too small to split) and of the raised cut levels used; it is ``+inf`` when an
enclosure is unbounded. The witness side is
the incumbent's rounded value. Every decision is deterministic for a seed, except where the time
budget stops a run (or cuts the initial local polishing, which may use a quarter of it). The
split record is returned as a :class:`~.proof.ProofTree`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import sympy as sp
from sympy.logic.boolalg import to_nnf

from canav_verify.bounds import _compile
from canav_verify.bounds.bracket import Bracket
from canav_verify.bounds.centered import centered_evaluator, choose_multipliers, relaxed_forms
from canav_verify.bounds.compass import compass_search
from canav_verify.bounds.contractor import box_contractor, relations
from canav_verify.bounds.disc_clip import discs_of
from canav_verify.bounds.options import SearchOptions
from canav_verify.bounds.proof import BOUNDED, OUTSIDE, ProofTree, split_point
from canav_verify.bounds.region import Region
from canav_verify.bounds.taylor import with_taylor
from canav_verify.bounds.vertex import vertex_evaluator, vertex_parts
from canav_verify.bounds.witness import WitnessSearch
from canav_verify.errors import ArgumentError

__all__ = ["EmptinessResult", "bound_inf", "bound_sup", "prove_empty"]

METHOD = "interval-bnb"
SPLIT_RULES = ("scaled", "absolute", "smear")
_TINY = 1e-300
_N_CANDIDATES = 16  # midpoints of the best children tried as witnesses per batch
_POLISH_EVERY = 64  # batches between local polishes of a new incumbent
_N_SAMPLES_IN_BOX = 8  # ... and, with contraction, seeded samples in each of those children
_MAX_BACKOFF = 16  # at most this many batches between two witness-candidate attempts
_DEFER_BATCHES = 2  # with contraction: batches before the witness search's local polish
_N_COMPASS = 4  # with contraction: the best feasible candidates improved by compass search
_COMPASS_STEPS = 24  # ... in at most this many steps (bounds.compass)
_PATTERN = (1.0, 2.0, 4.0)  # with pattern=True: scalings of the last move tried (bounds.compass)
_N_PATTERN_STARTS = 4  # ... and the best feasible samples searched before the first batch
_PATTERN_STEPS = 28  # ... in at most this many steps; in the loop, only when the bound is
_NEAR = 8.0  # within this many target gaps of the witness
_MIN_GAIN = 0.01  # a contraction is kept (and recorded) when a side shrinks by >= 1 % of it


# ---- the open list ------------------------------------------------------------------------
_ROWS = ("lo", "hi", "ub", "id", "inside", "sdim")


class _Open:
    """Open boxes in preallocated arrays (capacity fixed: bounded memory).

    Rows ``[0, F)`` are the *front*: every box with bound ``>= tau``; rows ``[F, n)`` the back,
    with bounds ``<= tau``. Popping selects among the front only (``argpartition`` over a few
    thousand rows instead of the whole list); when the front runs short it is rebuilt from the
    ``front_size`` best boxes (one selection over the whole list, amortized over many pops).
    """

    def __init__(self, cap: int, d: int, front_size: int):
        self.cap = cap
        self.lo = np.empty((cap, d))
        self.hi = np.empty((cap, d))
        self.ub = np.empty(cap)
        self.id = np.empty(cap, dtype=np.int64)
        self.inside = np.empty(cap, dtype=bool)
        self.sdim = np.empty(cap, dtype=np.int16)  # preferred split dimension, -1: none
        self.n = 0
        self.F = 0
        self.tau = math.inf
        self.K = front_size

    def _move(self, src, dst):
        for name in _ROWS:
            a = getattr(self, name)
            a[dst] = a[src]

    def _write(self, dst, values):
        for name, v in zip(_ROWS, values, strict=True):
            getattr(self, name)[dst] = v

    def push(self, lo, hi, ub, ids, inside, sdim):
        front = ub >= self.tau
        mf = int(front.sum())
        n, F = self.n, self.F
        if mf:
            disp = min(mf, n - F)  # back rows in the way of the front's growth
            at = max(n, F + mf)
            self._move(slice(F, F + disp), slice(at, at + disp))
            self._write(slice(F, F + mf), (lo[front], hi[front], ub[front], ids[front],
                                           inside[front], sdim[front]))
            self.F = F + mf
        n += mf
        back = ~front
        mb = len(ub) - mf
        if mb:
            self._write(slice(n, n + mb), (lo[back], hi[back], ub[back], ids[back],
                                           inside[back], sdim[back]))
        self.n = n + mb

    def max_ub(self) -> float:
        if self.F:
            return float(self.ub[:self.F].max())
        return float(self.ub[:self.n].max()) if self.n else -math.inf

    def _rebuild(self):
        n = self.n
        K = min(n, self.K)
        if K < n:
            idx = np.argpartition(-self.ub[:n], K - 1)
            perm = np.concatenate([idx[:K], idx[K:]])
            for name in _ROWS:
                a = getattr(self, name)
                a[:n] = a[perm]
            self.tau = float(self.ub[:K].min())
        else:
            self.tau = float(self.ub[:n].min()) if n else math.inf
        self.F = K

    def pop_best(self, k: int):
        """Remove the ``k`` boxes with the largest bounds; return them ordered by box id."""
        if self.F < k or self.F > max(4 * self.K, self.n // 16):
            self._rebuild()
        F, n = self.F, self.n
        k = min(k, F)
        if k < F:
            idx = np.argpartition(-self.ub[:F], k - 1)[:k]
        else:
            idx = np.arange(F)
        idx = idx[np.argsort(self.id[idx], kind="stable")]
        out = tuple(getattr(self, name)[idx].copy() for name in _ROWS)
        # close the holes inside the front with its last rows, then the gap with the back's
        gone = np.zeros(F, dtype=bool)
        gone[idx] = True
        new_F = F - k
        holes = np.flatnonzero(gone[:new_F])
        movers = new_F + np.flatnonzero(~gone[new_F:])
        self._move(movers, holes)
        tail = min(k, n - F)
        if tail:
            self._move(slice(n - tail, n), slice(new_F, new_F + tail))
        self.F, self.n = new_F, n - k
        return out

    def prune_below(self, threshold: float) -> float:
        """Drop boxes with bound ``< threshold``; return the largest dropped bound."""
        n, F = self.n, self.F
        drop = self.ub[:n] < threshold
        if not drop.any():
            return -math.inf
        worst = float(self.ub[:n][drop].max())
        keep = np.flatnonzero(~drop)
        for name in _ROWS:
            a = getattr(self, name)
            a[:keep.size] = a[keep]
        self.F = int(np.count_nonzero(~drop[:F]))
        self.n = keep.size
        return worst


class _Codes:
    """Growable claim code per box id (BOUNDED unless proved OUTSIDE)."""

    def __init__(self):
        self.a = np.full(1024, BOUNDED, dtype=np.uint8)

    def ensure(self, n: int):
        if n > self.a.size:
            new = np.full(max(n, 2 * self.a.size), BOUNDED, dtype=np.uint8)
            new[:self.a.size] = self.a
            self.a = new

    def set_outside(self, ids):
        self.a[ids] = OUTSIDE


@dataclass(frozen=True)
class _Run:
    """Raw result of one branch and bound run, in terms of ``g``."""

    upper: float          # sound: sup g <= upper
    lower: float          # witness: g(point) >= lower
    point: np.ndarray | None
    boxes: int
    seconds: float
    status: str
    message: str
    tree_parent: np.ndarray
    tree_dim: np.ndarray
    leaf_codes: np.ndarray
    contractions: tuple = ()  # (ids, lo, hi) of the recorded contractions, ids increasing


def _preferred_dim(smear, width, scale, ids, inside) -> np.ndarray:
    """Split dimension by the smear rule (-1: use the widest scaled side).

    The dimension of largest smear ``|dg/dz_k(X)| * w_k``; a box with an unbounded smear (a
    gradient singular on the box, e.g. a robot on the target) is cut along its widest scaled
    side among those with a non-zero smear instead: cutting the singular dimension would go on
    down to the float resolution. A
    dimension the objective does not depend on is never cut by this rule, even where the
    constraint is undecided: the box's bound holds on the whole box, so an undecided box costs
    tightness only if the objective is low there, and then its smear drives the cuts (a rule
    that also cut the widest side of undecided boxes cut the target's dimensions in the
    target-relative frame, which multiplied the boxes without tightening anything).
    """
    n = len(ids)
    if smear is None:
        return np.full(n, -1, dtype=np.int16)
    j = np.argmax(smear, axis=1).astype(np.int16)
    singular = ~np.isfinite(smear).all(axis=1)
    if singular.any():
        w = np.where(smear[singular] != 0.0, width[singular] / scale, -1.0)
        j[singular] = np.argmax(w, axis=1)
    j[~(smear.max(axis=1) > 0.0)] = -1
    return j


def _near(U: float, L: float, gap: float, atol: float) -> bool:
    """``U - L`` within ``_NEAR`` times the target gap."""
    if not (math.isfinite(U) and math.isfinite(L)):
        return False
    return U - L <= _NEAR * max(gap * max(abs(L), abs(U), _TINY), atol)


def _converged(U: float, L: float, gap: float, atol: float = 0.0) -> bool:
    if not (math.isfinite(U) and math.isfinite(L)):
        return False
    return U - L <= max(gap * max(abs(L), abs(U), _TINY), atol)


def _branch_and_bound(g_box: Callable, region: Region, search: WitnessSearch | None, *,
                      budget_s: float, max_boxes: int, gap: float, seed: int,
                      atol: float = 0.0,
                      progress: Callable | None, batch: int, max_open: int,
                      n_samples: int, n_starts: int, split: str = "scaled",
                      stop_at_witness: bool = False,
                      prepare: Callable | None = None,
                      contract: Callable | None = None, empty_code: int = BOUNDED,
                      cut_gap: float = 0.0, split_levels: int = 1,
                      relations: tuple = (None, False), starts=()) -> _Run:
    """Maximise ``g`` over ``region``.

    ``g_box(lo, hi) -> (glo, ghi, smear)`` encloses ``g`` on boxes; ``smear`` (shape ``(n, d)``
    or None) chooses the split dimension (see :func:`_preferred_dim`). ``prepare(point)``, if
    given, is called once with the initial witness (or None) before any box is enclosed.
    ``contract(lo, hi, inc, inside) -> (lo, hi, empty)``, if given, narrows new boxes by
    constraint propagation (:mod:`.contractor`; region constraints where ``inside`` is False,
    the objective cut ``g >= inc``); significant contractions are recorded in the tree and an
    emptied box becomes a leaf with claim ``empty_code``. ``cut_gap > 0`` raises the cut (and the
    pruning level) above the incumbent by that share of the gap (see ``cut_level``). With
    ``contract``, the witness candidates of each attempt are also improved by a compass search
    (:mod:`.compass`). ``relations = (R, whole)``: ``R(P) -> (n, K)``, if not None (the
    region's conjuncts ``e_k >= 0`` in floats; ``whole``: they are the whole constraint), turns
    on the compass search's boundary restoration and pattern moves, and a first compass search
    from the best samples before the first batch (``split_levels``: see ``bound_sup``).
    """
    t0 = time.perf_counter()
    d = region.dim
    root_lo, root_hi = region.lo, region.hi
    root_w = root_hi - root_lo
    scale = np.where(root_w > 0, root_w, 1.0) if split != "absolute" else np.ones(d)
    last_report = t0

    def elapsed():
        return time.perf_counter() - t0

    # incumbent from the witness search
    inc, inc_point = -math.inf, None
    # With contraction the local polish of the witness search waits _DEFER_BATCHES batches
    # (same seed, same starts): a query the contractor settles at once never pays for it. Not
    # with ``prepare`` (centred forms choose their multipliers from the polished witness).
    deferred = contract is not None and n_starts > 0 and not stop_at_witness and prepare is None

    def witness_search(starts):
        # local polishing may use at most a quarter of the budget
        return search.run(seed=seed, n_samples=n_samples, n_starts=starts,
                          deadline=t0 + 0.25 * budget_s)

    relations, whole = relations
    pattern = _PATTERN if relations is not None else ()

    def improve(S, step, iters):
        """Compass search from the points ``S`` (``contract`` only; bounds.compass)."""
        return compass_search(search.float_g, None if whole else region.margin, root_lo,
                              root_hi, S, np.broadcast_to(step, S.shape), iters=iters,
                              relations=relations, pattern=pattern)

    S = np.zeros((0, d))
    if relations is not None and search is not None and not stop_at_witness:
        # the best samples by the float margin and objective (the witness search's own seeded
        # samples), searched along the region's boundary before the first batch
        P = np.random.default_rng(seed).uniform(root_lo, root_hi, size=(n_samples, d))
        with np.errstate(invalid="ignore"):
            P = P[region.margin(P) > 0]
        S = P[np.argsort(-np.nan_to_num(search.float_g(P), nan=-np.inf),
                         kind="stable")[:_N_PATTERN_STARTS]]
    if search is not None and n_samples + n_starts > 0 and (n_starts > 0 or not S.size):
        # (with the pattern search and no local polish the samples above replace it)
        w = witness_search(0 if deferred else n_starts)
        if w.point is None and deferred:  # no feasible sample: the full search at once
            deferred, w = False, witness_search(n_starts)
        if w.point is not None:
            inc, inc_point = search.sign * w.value, w.point
    if relations is not None and search is not None and not stop_at_witness:
        if inc_point is not None:
            S = np.concatenate([S, inc_point[None, :]])
        if S.size:
            Q = np.concatenate([S, improve(S, 0.25 * root_w, _PATTERN_STEPS)])
            feas = region.feasible(Q)
            if feas.any():
                p, val = search.best(Q[feas])
                if val > inc:
                    inc, inc_point = val, p
    if len(starts) and search is not None:  # issue 16: given witness candidates (seeds)
        P = np.asarray(starts, dtype=np.float64).reshape(-1, d)
        feas = region.feasible(P)
        if feas.any():
            p, val = search.best(P[feas])
            if val > inc:
                inc, inc_point = val, p
    if prepare is not None:
        prepare(inc_point)
    if stop_at_witness and inc_point is not None:
        # a feasible point is already the answer; the tree is the bare root
        return _Run(0.0, inc, inc_point, 0, elapsed(), "converged", "feasible point found",
                    np.zeros(0, np.int32), np.zeros(0, np.uint8),
                    np.array([BOUNDED], np.uint8), ())

    codes = _Codes()
    cand_rng = np.random.default_rng(seed)  # witness candidates inside contracted boxes
    rec_ids: list[np.ndarray] = []   # contractions: box ids and contracted corners
    rec_lo: list[np.ndarray] = []
    rec_hi: list[np.ndarray] = []

    floor = -math.inf  # the sound side is at least every cut level used (see cut_level)

    def cut_level():
        """The objective cut and pruning level: the incumbent, raised by a share of the gap.

        Points with ``g`` below ``inc + eps`` may be removed when the sound side is kept at
        least ``inc + eps`` (``floor``): with ``eps = cut_gap * max(gap |inc|, atol)``,
        ``cut_gap <= 1/2``, the final gap stays within the target.
        """
        nonlocal floor
        if not math.isfinite(inc) or cut_gap == 0.0:
            return inc
        lev = inc + cut_gap * max(gap * abs(inc), atol)
        floor = max(floor, lev)
        return lev

    fused = contract is not None and getattr(contract, "classifies", False)

    def contracted(lo, hi, ids, inside, truth=False):
        """Contract new boxes; record the significant contractions; drop the emptied boxes.

        ``truth``: the boxes are not classified yet; the contractor's first forward pass
        classifies them (``fused``: the constraint is its conjuncts), and boxes it proves
        outside become ``OUTSIDE`` leaves without a contraction record, as after
        ``region.classify``.
        """
        if truth:
            nlo, nhi, empty, yes, no = contract(lo, hi, cut_level(), inside, truth=True)
            no &= ~inside
            if no.any():
                codes.set_outside(ids[no])
                keep = ~no
                lo, hi, ids, inside = lo[keep], hi[keep], ids[keep], inside[keep]
                nlo, nhi, empty, yes = nlo[keep], nhi[keep], empty[keep], yes[keep]
            inside = inside | yes
        else:
            nlo, nhi, empty = contract(lo, hi, cut_level(), inside)
        w = hi - lo
        with np.errstate(invalid="ignore", divide="ignore"):
            gain = np.where(w > 0, ((nlo - lo) + (hi - nhi)) / np.where(w > 0, w, 1.0), 0.0)
        sig = empty | (gain >= _MIN_GAIN).any(axis=1)
        if sig.any():
            rl, rh = nlo[sig].copy(), nhi[sig].copy()
            rl[empty[sig]] = rh[empty[sig]] = np.nan
            rec_ids.append(ids[sig].astype(np.int64))
            rec_lo.append(rl)
            rec_hi.append(rh)
            lo = np.where(sig[:, None], nlo, lo)
            hi = np.where(sig[:, None], nhi, hi)
        if empty.any():
            if empty_code == OUTSIDE:
                codes.set_outside(ids[empty])
            live = ~empty
            lo, hi, ids, inside, sig = lo[live], hi[live], ids[live], inside[live], sig[live]
        und = np.flatnonzero(sig & ~inside)
        if und.size:  # a contracted box may now be certainly inside
            inside = inside.copy()
            inside[und] = region.classify(lo[und], hi[und])[0]
        return lo, hi, ids, inside

    parents: list[np.ndarray] = []
    dims: list[np.ndarray] = []
    n_splits = 0
    boxes = 1
    pruned_max = -math.inf   # largest bound of a leaf dropped below the incumbent
    stuck_max = -math.inf    # largest bound of a leaf too small to split
    open_ = _Open(max_open, d, front_size=max(8 * batch, 4096))

    inside0, outside0 = region.classify(root_lo[None, :], root_hi[None, :])
    r_lo, r_hi, r_id = root_lo[None, :], root_hi[None, :], np.zeros(1, np.int64)
    if contract is not None and not outside0[0]:
        r_lo, r_hi, r_id, inside0 = contracted(r_lo, r_hi, r_id, inside0)
    if outside0[0]:
        codes.set_outside([0])
    elif r_id.size:
        glo, ghi, sm = g_box(r_lo, r_hi)
        open_.push(r_lo, r_hi, ghi, r_id, inside0,
                   _preferred_dim(sm, r_hi - r_lo, scale, r_id, inside0))

    status, message = "budget", ""
    since_polish, inc_polished = 0, not deferred
    it, next_try, interval = 0, 0, 1  # witness candidates: exponential back-off when useless
    while True:
        it += 1
        U = max(open_.max_ub(), pruned_max, stuck_max, floor)
        if inc_point is not None and _converged(U, inc, gap, atol):
            status, message = "converged", f"relative gap <= {gap:g}"
            break
        if open_.n == 0:
            if inc_point is None and pruned_max == stuck_max == -math.inf:
                status, message = "empty-region", "every box is proved outside the region"
            elif inc_point is None:
                status, message = "budget", "boxes too small to split and no feasible point"
            else:
                status, message = "converged", "every box is resolved"
            break
        if elapsed() >= budget_s:
            status, message = "budget", f"time budget {budget_s:g} s"
            break
        if deferred and it > _DEFER_BATCHES:
            deferred, w = False, witness_search(n_starts)
            if w.point is not None and search.sign * w.value > inc:
                inc, inc_point, inc_polished = search.sign * w.value, w.point, True
        if boxes >= max_boxes:
            status, message = "budget", f"box budget {max_boxes}"
            break
        k = min(batch, open_.n)
        if open_.n + k > open_.cap:
            pruned_max = max(pruned_max, open_.prune_below(inc))
            if open_.n + k > open_.cap:
                status, message = "budget", f"open list full ({open_.cap} boxes)"
                break
        lo, hi, ub, ids, inside, sdim = open_.pop_best(k)
        k = ids.size
        n_popped = k

        # bisect along the preferred (smear) side, else the widest scaled side, among the
        # sides that can still be cut
        mids = split_point(lo, hi)
        can = (lo < mids) & (mids < hi)
        score = np.where(can, (hi - lo) / scale, -1.0)
        j = np.argmax(score, axis=1)
        r = np.arange(k)
        pref = sdim >= 0
        if pref.any():
            jp = np.where(pref, sdim, 0).astype(np.intp)
            j = np.where(pref & can[r, jp], jp, j)
        ok = can[r, j]
        mid = mids[r, j]
        if not ok.all():
            stuck_max = max(stuck_max, float(ub[~ok].max()))
            lo, hi, ids, inside, j, mid = lo[ok], hi[ok], ids[ok], inside[ok], j[ok], mid[ok]
            k = int(ok.sum())
            r = np.arange(k)
            if k == 0:
                continue
        parents.append(ids.astype(np.int32))
        dims.append(j.astype(np.uint8))
        ks = n_splits + np.arange(k, dtype=np.int64)
        n_splits += k
        codes.ensure(2 * n_splits + 1)
        clo = np.concatenate([lo, lo])
        chi = np.concatenate([hi, hi])
        chi[r, j] = mid
        clo[k + r, j] = mid
        cid = np.concatenate([2 * ks + 1, 2 * ks + 2])
        cin = np.concatenate([inside, inside])
        boxes += 2 * k
        # multisection: when few boxes are open, cut the children again (widest scaled side)
        # before any enclosure, so that one vectorized step covers several tree levels
        extra = 0 if split_levels == 1 else \
            min(split_levels - 1, int(math.log2(max(batch / n_popped, 1.0))))
        for _ in range(extra):
            m = cid.size
            mids = split_point(clo, chi)
            can = (clo < mids) & (mids < chi)
            jj = np.argmax(np.where(can, (chi - clo) / scale, -1.0), axis=1)
            rr = np.arange(m)
            sp_ = np.flatnonzero(can[rr, jj])
            if sp_.size == 0:
                break
            q, jq, mq = sp_.size, jj[sp_], mids[sp_, jj[sp_]]
            parents.append(cid[sp_].astype(np.int32))
            dims.append(jq.astype(np.uint8))
            ks = n_splits + np.arange(q, dtype=np.int64)
            n_splits += q
            codes.ensure(2 * n_splits + 1)
            rq = np.arange(q)
            llo, lhi = clo[sp_], chi[sp_].copy()
            ulo = llo.copy()
            lhi[rq, jq] = mq
            ulo[rq, jq] = mq
            rest = np.ones(m, dtype=bool)
            rest[sp_] = False
            clo = np.concatenate([clo[rest], llo, ulo])
            chi = np.concatenate([chi[rest], lhi, chi[sp_]])
            cid = np.concatenate([cid[rest], 2 * ks + 1, 2 * ks + 2])
            cin = np.concatenate([cin[rest], cin[sp_], cin[sp_]])
            boxes += 2 * q

        # constraint (only where the parent was undecided: inside is inherited)
        und = np.flatnonzero(~cin) if not fused else np.zeros(0, np.intp)
        keep = np.ones(cid.size, dtype=bool)
        if und.size:
            yes, no = region.classify(clo[und], chi[und])
            cin[und] = yes
            keep[und[no]] = False
            codes.set_outside(cid[und[no]])
        clo, chi, cid, cin = clo[keep], chi[keep], cid[keep], cin[keep]
        if contract is not None and cid.size:  # (fused: the contractor classifies them)
            clo, chi, cid, cin = contracted(clo, chi, cid, cin, truth=fused)
        if cid.size == 0:
            continue
        if hasattr(g_box, "level"):  # bounds.taylor: its tests only where they can matter
            g_box.level = cut_level() if contract is not None else inc
        glo, ghi, sm = g_box(clo, chi)
        # prune against the incumbent (strict: the box holding the incumbent always survives),
        # or against the raised cut level (then the sound side is at least that level)
        low = ghi < (cut_level() if contract is not None else inc)
        if low.any():
            pruned_max = max(pruned_max, float(ghi[low].max()))
            live = ~low
            clo, chi, cid, cin, ghi = clo[live], chi[live], cid[live], cin[live], ghi[live]
            sm = None if sm is None else sm[live]
        if cid.size == 0:
            continue
        csd = _preferred_dim(sm, chi - clo, scale, cid, cin)

        # witness candidates: midpoints of the best children
        if search is not None and it >= next_try:
            top = np.argsort(-ghi, kind="stable")[:_N_CANDIDATES]
            P = split_point(clo[top], chi[top])
            if contract is not None:  # contracted boxes hug the optimum: sample them too
                u = cand_rng.random((_N_SAMPLES_IN_BOX, *clo[top].shape))
                P = np.concatenate([P, (clo[top] + u * (chi[top] - clo[top])).reshape(-1, d)])
            feas = region.feasible(P)
            if contract is not None and not stop_at_witness and (
                    not pattern or _near(U, inc, gap, atol)):  # compass search from the best
                # of them and the incumbent (with pattern=True only once the bound is within
                # _NEAR target gaps of the witness: measured, earlier searches cost more than
                # they gain, and then the witness is what the gap waits for)
                S = P[feas]
                S = S[np.argsort(-np.nan_to_num(search.float_g(S), nan=-np.inf),
                                 kind="stable")[:_N_COMPASS]]
                if inc_point is not None:
                    S = np.concatenate([S, inc_point[None, :]])
                Q = improve(S, 0.25 * (chi[top[0]] - clo[top[0]]), _COMPASS_STEPS)
                P, feas = np.concatenate([P, Q]), np.concatenate([feas, region.feasible(Q)])
            improved = False
            if feas.any():
                p, val = search.best(P[feas])
                if val > inc:
                    inc, inc_point, inc_polished, improved = val, p, False, True
            interval = 1 if improved else min(2 * interval, _MAX_BACKOFF)
            next_try = it + interval
        open_.push(clo, chi, ghi, cid, cin, csd)

        since_polish += 1
        if search is not None and not inc_polished and since_polish >= _POLISH_EVERY:
            p, val = search.best(search.polish(inc_point[None, :]))
            if val > inc:
                inc, inc_point = val, p
            inc_polished, since_polish = True, 0
        if progress is not None and time.perf_counter() - last_report >= 0.5:
            last_report = time.perf_counter()
            progress(boxes, inc, max(open_.max_ub(), pruned_max, stuck_max, floor), elapsed())

    # final polish of the incumbent (improves the witness side only; skipped when converged)
    if search is not None and (status != "converged" or contract is None) \
            and inc_point is not None \
            and not inc_polished:
        p, val = search.best(search.polish(inc_point[None, :]))
        if val > inc:
            inc, inc_point = val, p
    U = max(open_.max_ub(), pruned_max, stuck_max, floor)
    if status == "budget" and inc_point is not None and _converged(U, inc, gap, atol):
        status, message = "converged", f"relative gap <= {gap:g} (after polishing the witness)"
    parent = np.concatenate(parents) if parents else np.zeros(0, np.int32)
    dim = np.concatenate(dims) if dims else np.zeros(0, np.uint8)
    split = np.zeros(2 * n_splits + 1, dtype=bool)
    split[parent] = True
    codes.ensure(2 * n_splits + 1)
    leaf_codes = codes.a[:2 * n_splits + 1][~split].copy()
    if progress is not None:
        progress(boxes, inc, U, elapsed())
    order = np.argsort(np.concatenate(rec_ids), kind="stable") if rec_ids else None
    d_ = region.dim
    contractions = (np.zeros(0, np.int64), np.zeros((0, d_)), np.zeros((0, d_))) \
        if order is None else tuple(np.concatenate(a)[order] for a in (rec_ids, rec_lo, rec_hi))
    return _Run(U, inc, inc_point, boxes, elapsed(), status, message, parent, dim, leaf_codes,
                contractions)


# ---- public API -----------------------------------------------------------------------------
def _check_common(region, budget_s, max_boxes, gap, seed, progress, batch, max_open,
                  n_samples, n_starts):
    if not isinstance(region, Region):
        raise ArgumentError(f"region: must be a Region, got {type(region).__name__}")
    if isinstance(budget_s, bool) or not isinstance(budget_s, int | float) \
            or not budget_s > 0 or not math.isfinite(budget_s):
        raise ArgumentError(f"budget_s: must be a finite number > 0, got {budget_s!r}")
    if isinstance(gap, bool) or not isinstance(gap, int | float) or not 0 <= gap < math.inf:
        raise ArgumentError(f"gap: must be a finite number >= 0, got {gap!r}")
    for name, v, lo in (("max_boxes", max_boxes, 1), ("seed", seed, 0), ("batch", batch, 1),
                        ("max_open", max_open, 1), ("n_samples", n_samples, 0),
                        ("n_starts", n_starts, 0)):
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < lo:
            raise ArgumentError(f"{name}: must be an integer >= {lo}, got {v!r}")
    if progress is not None and not callable(progress):
        raise ArgumentError(f"progress: must be callable or None, got {progress!r}")


def _bound(kind, f, region, *, budget_s, max_boxes, gap, atol, seed, progress, batch,
           max_open, n_samples, n_starts, split, centered=False, contract=False,
           cut_gap=0.0, split_levels=1, pattern=False, contract_rounds=2,
           vertex=False, taylor=False, starts=()) -> Bracket:
    _check_common(region, budget_s, max_boxes, gap, seed, progress, batch, max_open,
                  n_samples, n_starts)
    if isinstance(atol, bool) or not isinstance(atol, int | float) or not 0 <= atol < math.inf:
        raise ArgumentError(f"atol: must be a finite number >= 0, got {atol!r}")
    if split not in SPLIT_RULES:
        raise ArgumentError(f"split: must be one of {SPLIT_RULES}, got {split!r}")
    if not isinstance(centered, bool):
        raise ArgumentError(f"centered: must be True or False, got {centered!r}")
    if not isinstance(contract, bool):
        raise ArgumentError(f"contract: must be True or False, got {contract!r}")
    if isinstance(cut_gap, bool) or not isinstance(cut_gap, int | float) \
            or not 0 <= cut_gap <= 0.5:
        raise ArgumentError(f"cut_gap: must be a number in [0, 0.5], got {cut_gap!r}")
    if isinstance(split_levels, bool) or not isinstance(split_levels, int | np.integer) \
            or not 1 <= split_levels <= 8:
        raise ArgumentError(f"split_levels: must be an integer in [1, 8], got {split_levels!r}")
    if not isinstance(pattern, bool):
        raise ArgumentError(f"pattern: must be True or False, got {pattern!r}")
    if isinstance(contract_rounds, bool) or not isinstance(contract_rounds, int | np.integer) \
            or not 1 <= contract_rounds <= 16:
        raise ArgumentError(f"contract_rounds: must be an integer in [1, 16], got "
                            f"{contract_rounds!r}")
    if not isinstance(vertex, bool):
        raise ArgumentError(f"vertex: must be True or False, got {vertex!r}")
    if not isinstance(taylor, bool):
        raise ArgumentError(f"taylor: must be True or False, got {taylor!r}")
    if split == "smear" and not centered:
        raise ArgumentError("split: 'smear' needs the gradient enclosures of centered=True")
    forms = _compile.as_forms(f, region.symbols)
    E = _compile.enclosure_evaluator(region.symbols, forms)
    sign = 1.0 if kind == "sup" else -1.0
    state = {"multipliers": (), "C": None}
    prepare = None
    if centered:
        keep_smear = split == "smear"

        def prepare(point):
            mult = choose_multipliers(forms[0], region.constraint, region.symbols, point, kind)
            state["multipliers"] = mult
            state["C"] = centered_evaluator(
                region.symbols, forms, kind=kind,
                one_sided=relaxed_forms(forms, region.constraint, kind, mult))

        def g_box(lo, hi):
            a, b, sm = state["C"](lo, hi)
            sm = sm if keep_smear else None
            return (a, b, sm) if kind == "sup" else (-b, -a, sm)
    else:
        def g_box(lo, hi):
            a, b = E(lo, hi)
            return (a, b, None) if kind == "sup" else (-b, -a, None)
    if vertex:
        g_box = _with_vertex(g_box, forms, region, kind)
    if taylor:  # issues 16, 21: second-order bound and monotonicity test (bounds.taylor)
        g_box = with_taylor(g_box, forms, region, kind)
    search = WitnessSearch(forms, region, "max" if kind == "sup" else "min", interval=E)
    rep = None if progress is None else (
        lambda b, lo_g, up_g, s: progress(b, *sorted((sign * lo_g, sign * up_g)), s))
    run = _branch_and_bound(g_box, region, search, budget_s=float(budget_s),
                            max_boxes=int(max_boxes), gap=float(gap), atol=float(atol),
                            seed=int(seed), progress=rep, batch=int(batch),
                            max_open=int(max_open), n_samples=int(n_samples),
                            n_starts=int(n_starts), split=split, prepare=prepare,
                            contract=box_contractor(region, forms, kind,
                                                    rounds=int(contract_rounds))
                            if contract else None,
                            cut_gap=float(cut_gap) if contract else 0.0,
                            split_levels=int(split_levels),
                            relations=_relations(region) if contract and pattern
                            else (None, False), starts=starts)
    if run.status == "empty-region":
        lower = upper = -math.inf if kind == "sup" else math.inf
        bound = lower
    elif kind == "sup":
        lower, upper, bound = run.lower, run.upper, run.upper
    else:
        lower, upper, bound = -run.upper, -run.lower, -run.upper
    witness = None
    if run.point is not None:
        witness = {n: float(v) for n, v in zip(region.names, run.point, strict=True)}
    tree = ProofTree(kind=kind, bound=bound, symbols=region.names, root_lo=region.lo,
                     root_hi=region.hi, split_parent=run.tree_parent, split_dim=run.tree_dim,
                     leaf_codes=run.leaf_codes, multipliers=state["multipliers"],
                     **_contraction_fields(run))
    return Bracket(kind=kind, region=region.name, lower=lower, upper=upper, witness=witness,
                   method=METHOD, boxes=run.boxes, seconds=run.seconds, status=run.status,
                   message=run.message, proof=tree)


def _with_vertex(g_box, forms, region: Region, kind: str):
    """``g_box`` with its upper end lowered to the vertex enclosure of each form (sup only)."""
    parts = [vertex_parts(f, region.symbols) for f in forms]
    if kind != "sup" or not any(p is not None for p in parts):
        raise ArgumentError("vertex: needs a sup of a norm of affine vectors times factors "
                            "(bounds.vertex)")
    discs = discs_of(region.constraint, region.symbols)  # issues 16, 21: the wall's disc
    ups = [vertex_evaluator(region.symbols, p, discs=discs) for p in parts if p is not None]

    def boxed(lo, hi):
        a, b, sm = g_box(lo, hi)
        with np.errstate(all="ignore"):
            for up in ups:
                b = np.minimum(b, np.where(np.isnan(v := up(lo, hi)), np.inf, v))
        return a, b, sm
    return boxed


def _relations(region: Region) -> tuple[Callable | None, bool]:
    """The region's relational conjuncts ``e_k >= 0`` as one float evaluator (None: none), and
    whether they are the whole constraint (a conjunction of inequalities only)."""
    every = relations(region.constraint)
    rels = [r for r in every if r[2] == math.inf]  # no equalities
    if not rels:
        return None, False
    c = to_nnf(region.constraint, simplify=False)
    parts = c.args if isinstance(c, sp.And) else (c,)
    whole = len(rels) == len(parts)  # every conjunct an inequality, nothing else
    F = _compile.point_function(region.symbols, [e for e, _, _ in rels])
    lower = np.array([a for _, a, _ in rels])
    return (lambda P: F(P) - lower), whole


def _contraction_fields(run: _Run) -> dict:
    if not run.contractions or not run.contractions[0].size:
        return {}
    ids, lo, hi = run.contractions
    return {"contract_ids": ids, "contract_lo": lo, "contract_hi": hi}


_DOC_PARAMS = """
    Parameters
    ----------
    f : sympy.Expr or sequence of sympy.Expr
        Objective over ``region.symbols`` (compiled with ``interval_lambdify``), or several
        equivalent forms of it whose enclosures are intersected (the forms must be equal on
        the region; the replay must be given the same forms).
    region : Region
    budget_s : float, keyword-only
        Wall-clock budget in seconds.
    max_boxes : int, keyword-only
        Budget of evaluated boxes.
    gap : float, keyword-only
        Target relative gap ``|upper - lower| <= gap * max(|lower|, |upper|, tiny)``.
    atol : float, keyword-only
        Also stop when ``|upper - lower| <= atol`` (default 0: relative gap only; useful for
        an extremum that may be 0).
    seed : int, keyword-only
        Seed of the witness search (the run is deterministic for a seed unless the time budget
        stops it).
    progress : callable, optional
        ``progress(boxes, lower, upper, seconds)``, called about twice a second and at the end.
    batch : int, keyword-only
        Boxes bisected per vectorized step.
    max_open : int, keyword-only
        Capacity of the open list (memory bound; when full the run stops with ``"budget"``).
    n_samples, n_starts : int, keyword-only
        Uniform samples and local optimisations of the initial witness search.
    split : {"scaled", "absolute", "smear"}, keyword-only
        Bisect the widest side with widths scaled by the root box's widths (default) or in
        absolute units (better when every dimension has the same unit, e.g. metres), or the
        side of largest smear ``|df/dz_k| w_k`` (needs ``centered=True``; see
        :mod:`.centered`).
    centered : bool, keyword-only
        Also enclose the objective with its mean-value form (second-order tight; costs the
        objective's gradient) and intersect it with the natural enclosure. The replay re-proves
        such leaves with the same construction in arb.
    contract : bool, keyword-only
        Narrow every new box by constraint propagation before enclosing the objective
        (:mod:`.contractor`: HC4-revise on the region's relational conjuncts and on the
        objective cut ``f >= witness`` for a sup, ``f <= witness`` for an inf). Contractions
        are recorded in the proof tree and re-proved by the checker.
    cut_gap : float, keyword-only
        With ``contract=True``: raise the objective cut and the pruning level from the witness
        ``w`` to ``w + cut_gap * max(gap |w|, atol)`` (sup; mirrored for an inf), and keep the
        sound side at least that level, so the final gap still meets ``gap``. ``0`` (default):
        the cut is the witness itself; ``0.5`` spends half the gap on the cut and removes more
        of each box (about a third fewer boxes on bench_contractors' two-robot ``sup J``).
    split_levels : int, keyword-only
        Multisection: when fewer than ``batch`` boxes are popped, bisect each child again
        (widest scaled side) up to ``split_levels - 1`` more times before any enclosure, so
        that about ``2 batch`` boxes are enclosed per vectorized step and a step covers several
        tree levels (the intermediate boxes are inner nodes of the tree, never enclosed). ``1``
        (default): plain bisection. Pays where a step's cost is numpy's per-call overhead (a
        few open boxes: easy queries near their optimum).
    pattern : bool, keyword-only
        With ``contract=True``: the compass witness search also restores trial points onto the
        region's boundary (Newton steps on its relational conjuncts) and tries pattern moves
        (the last successful move again, scaled 1, 2, 4); it runs from the best few feasible
        samples and the witness before the first batch (:mod:`.compass`), and in the later
        witness attempts only once the bound is within 8 target gaps of the witness. Sups on
        curved boundaries and ridges (robots on the workspace circle, robots together) reach
        their witness in a few milliseconds instead of trailing the bound.
    contract_rounds : int, keyword-only
        With ``contract=True``: forward-backward rounds per contraction (default 2; fewer when
        a round shrinks no side by 1 %). ``1`` is cheaper per box and, with multisection,
        measured faster overall on bench_contractors' two-robot ``sup J``.
    vertex : bool, keyword-only
        Sup only, for an objective ``||sum_k a_k(z) u_k(z)||`` with affine ``a_k``: also bound
        it by the vertex enclosure (:mod:`.vertex`: its max over a box is at a vertex) and keep
        the lower of the two upper ends. The checker re-proves such leaves by its own vertex
        test (:mod:`canav_verify.checker.vertex`).
    taylor : bool, keyword-only
        Sup only, for a product of clamps ``Max(e, beta)`` the region implies and square roots:
        also bound ``log f`` by its second-order Taylor form and drop the boxes the
        monotonicity test proves hold no maximiser (:mod:`.taylor`, :mod:`.monotone`). The
        checker re-proves such leaves by its own tests (:mod:`canav_verify.checker.taylor`).
    starts : sequence of points, keyword-only (through ``options``)
        Witness candidates in the region's dimensions (e.g. certify's polished structured
        seeds), taken as the first incumbent where feasible and better.
    options : SearchOptions, optional
        All of the above as one frozen object (:mod:`.options`); when given, it replaces them.

    Returns
    -------
    Bracket
        With ``proof``, the replayable bisection tree.
"""


def bound_sup(f, region: Region, *, budget_s: float = 60.0, max_boxes: int = 2_000_000,
              gap: float = 1e-2, atol: float = 0.0, seed: int = 0,
              progress: Callable | None = None, batch: int = 1024, max_open: int = 1_000_000,
              n_samples: int = 2048, n_starts: int = 8, split: str = "scaled",
              centered: bool = False, contract: bool = False, cut_gap: float = 0.0,
              split_levels: int = 1, pattern: bool = False, contract_rounds: int = 2,
              vertex: bool = False, taylor: bool = False,
              options: SearchOptions | None = None) -> Bracket:
    if options is not None:  # the options object replaces the keywords (bounds.options)
        return _bound("sup", f, region, **options.keywords())
    return _bound("sup", f, region, budget_s=budget_s, max_boxes=max_boxes, gap=gap, atol=atol,
                  seed=seed, progress=progress, batch=batch, max_open=max_open,
                  n_samples=n_samples, n_starts=n_starts, split=split, centered=centered,
                  contract=contract, cut_gap=cut_gap, split_levels=split_levels,
                  pattern=pattern, contract_rounds=contract_rounds, vertex=vertex,
                  taylor=taylor)


def bound_inf(f, region: Region, *, budget_s: float = 60.0, max_boxes: int = 2_000_000,
              gap: float = 1e-2, atol: float = 0.0, seed: int = 0,
              progress: Callable | None = None, batch: int = 1024, max_open: int = 1_000_000,
              n_samples: int = 2048, n_starts: int = 8, split: str = "scaled",
              centered: bool = False, contract: bool = False, cut_gap: float = 0.0,
              split_levels: int = 1, pattern: bool = False, contract_rounds: int = 2,
              vertex: bool = False, taylor: bool = False,
              options: SearchOptions | None = None) -> Bracket:
    if options is not None:  # the options object replaces the keywords (bounds.options)
        return _bound("inf", f, region, **options.keywords())
    return _bound("inf", f, region, budget_s=budget_s, max_boxes=max_boxes, gap=gap, atol=atol,
                  seed=seed, progress=progress, batch=batch, max_open=max_open,
                  n_samples=n_samples, n_starts=n_starts, split=split, centered=centered,
                  contract=contract, cut_gap=cut_gap, split_levels=split_levels,
                  pattern=pattern, contract_rounds=contract_rounds, vertex=vertex,
                  taylor=taylor)


bound_sup.__doc__ = ("Sound upper bound and witness lower bound of ``sup f`` over ``region``.\n"
                     + _DOC_PARAMS)
bound_inf.__doc__ = ("Sound lower bound and witness upper bound of ``inf f`` over ``region``.\n"
                     + _DOC_PARAMS)


@dataclass(frozen=True)
class EmptinessResult:
    """Outcome of :func:`prove_empty`.

    Attributes
    ----------
    empty : bool or None
        True: proved empty (``tree`` has only ``OUTSIDE`` leaves). False: ``witness`` is a
        certainly feasible point. None: the budget ran out first.
    witness : dict or None
    tree : ProofTree or None
        The emptiness proof (kind ``"empty"``) when ``empty`` is True.
    boxes : int
    seconds : float
    status : str
    """

    empty: bool | None
    witness: dict | None
    tree: ProofTree | None
    boxes: int
    seconds: float
    status: str


def prove_empty(region: Region, *, budget_s: float = 30.0, max_boxes: int = 1_000_000,
                seed: int = 0, progress: Callable | None = None, batch: int = 1024,
                max_open: int = 1_000_000, n_samples: int = 2048,
                contract: bool = False) -> EmptinessResult:
    """Prove ``region`` empty, or find a certainly feasible point.

    A branch and bound on the constant 0: boxes the constraint proves outside are dropped; the
    midpoints of the others are tried as feasible points. See :class:`EmptinessResult`.
    """
    _check_common(region, budget_s, max_boxes, 0.0, seed, progress, batch, max_open,
                  n_samples, 1)
    search = WitnessSearch(sp.Integer(0), region, "max")

    def g_box(lo, hi):
        z = np.zeros(len(lo))
        return z, z, None

    run = _branch_and_bound(g_box, region, search, budget_s=float(budget_s),
                            max_boxes=int(max_boxes), gap=0.0, seed=int(seed),
                            progress=progress, batch=int(batch), max_open=int(max_open),
                            n_samples=int(n_samples), n_starts=2, stop_at_witness=True,
                            contract=box_contractor(region) if contract else None,
                            empty_code=OUTSIDE)
    if run.status == "empty-region":
        tree = ProofTree(kind="empty", bound=math.nan, symbols=region.names, root_lo=region.lo,
                         root_hi=region.hi, split_parent=run.tree_parent,
                         split_dim=run.tree_dim, leaf_codes=run.leaf_codes,
                         **_contraction_fields(run))
        return EmptinessResult(True, None, tree, run.boxes, run.seconds, run.status)
    if run.point is not None:
        w = {n: float(v) for n, v in zip(region.names, run.point, strict=True)}
        return EmptinessResult(False, w, None, run.boxes, run.seconds, "converged")
    return EmptinessResult(None, None, None, run.boxes, run.seconds, run.status)
